# @package _global_
# Every job a submitit job on this machine (pip install -e ".[slurm]"): the same code path as
# launcher=slurm -- pickled job, submitit's process, results collected by Hydra -- runnable anywhere,
# so a sweep can be tried here before it goes to a cluster.
# python -m museum.run -m launcher=submitit_local mode=apf,learn
defaults:
  - override /hydra/launcher: submitit_local
workers: 1
hydra:
  launcher:
    timeout_min: 60
    cpus_per_task: 1
    tasks_per_node: 1
    nodes: 1
    submitit_folder: ${hydra.sweep.dir}/.submitit/%j
