# @package _global_
# Every job a Ray task (pip install -e ".[ray]"); connects to RAY_ADDRESS or starts a local Ray.
defaults:
  - override /hydra/launcher: ray
workers: 1
hydra:
  launcher:
    ray:
      init:
        address: null
      remote:
        num_cpus: 1
