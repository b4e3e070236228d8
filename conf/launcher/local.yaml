# @package _global_
# Default: Hydra's basic launcher runs the jobs one after another; each job's episodes use every core, and
# each job queues its episodes before the job before it finishes (museum.run.PIPELINE).
