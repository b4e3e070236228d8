# No experiment tracker: the logs, job.json and the run catalog (museum-runs) hold everything.
name: none
