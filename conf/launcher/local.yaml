# @package _global_
# Default: Hydra's basic launcher runs the jobs one after another; each job's episodes use every core.
