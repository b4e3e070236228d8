"""Running jobs: a Hydra job's episodes, on a pool of workers, into a folder, tracked.

It owns the job (``job``: plan, resume, run, record), the worker pools and their forkserver
(``pools``, ``server_signals``), the compiled kernel loaded before a worker starts (``warm``), Hydra's side
of a sweep (``callbacks``, ``compose_once``), the run tracker (``tracking``) and the episodes of an
outside learner's policy (``policy``). ``museum.run`` is its command line.

It is the top of the flow and may import every other part of museum: the model, the logs, the
environment, the config and the files.
"""
