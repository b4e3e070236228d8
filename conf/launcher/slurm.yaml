# @package _global_
# Every job a SLURM job (pip install -e ".[slurm]"); its episodes use the cores SLURM gives it
# (workers=0: one worker per core). Try the same sweep locally first with launcher=submitit_local.
# Set on the command line, e.g.:
#   hydra.launcher.partition=cpu          the SLURM partition (default: the cluster's)
#   hydra.launcher.timeout_min=120        wall-time limit of each job, minutes
#   hydra.launcher.cpus_per_task=16       cores per job (= episode workers)
#   hydra.launcher.mem_gb=16              memory per job (an episode of the paper needs < 100 MB)
#   hydra.launcher.array_parallelism=64   how many jobs of the sweep's job array run at once
defaults:
  - override /hydra/launcher: submitit_slurm
hydra:
  launcher:
    timeout_min: 60
    cpus_per_task: 8
    tasks_per_node: 1
    mem_gb: 8
    partition: null
    array_parallelism: 256
    submitit_folder: ${hydra.sweep.dir}/.submitit/%j
