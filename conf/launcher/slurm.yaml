# @package _global_
# Every job a SLURM job (pip install -e ".[slurm]"); its episodes use the cores SLURM gives it.
# Override partition, time and cores on the command line: hydra.launcher.partition=...
defaults:
  - override /hydra/launcher: submitit_slurm
hydra:
  launcher:
    timeout_min: 60
    cpus_per_task: 8
    tasks_per_node: 1
    mem_gb: 8
