# @package _global_
# Every job a Ray task (pip install -e ".[ray]"). Joins the cluster at RAY_ADDRESS (e.g. `auto` after
# `ray start --head`); when it is unset, the cluster `ray start` last left running on this machine, and
# only when there is none a new local Ray. address=local always starts a new one.
defaults:
  - override /hydra/launcher: ray
workers: 1
hydra:
  launcher:
    ray:
      init:
        address: null
        # null: the plugin otherwise injects its CI default (75 MB), and Ray refuses any resource setting
        # when connecting to an existing cluster ("object_store_memory must not be provided"); set a
        # value here only for a new local Ray (address=local)
        object_store_memory: null
        # worker output would reach the driver after the sweep's summary, interleaved; each job's table
        # is in its job dir (summary.csv) and errors in sweep.json (true shows it anyway)
        log_to_driver: false
      remote:
        num_cpus: 1
