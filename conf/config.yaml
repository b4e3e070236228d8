# The primary config of `python -m museum.run`. Schemas and defaults: museum/config.py.
defaults:
  - base_config
  - scenario: simplest
  - team: homogeneous
  - targets: random_walk
  - mode: learn
  - record: mcap
  - tracking: none
  - model: calibrated
  - launcher: local
  - experiment: null
  - _self_
  - override hydra/job_logging: stdout
  - override hydra/help: museum

hydra:
  callbacks:
    sweep_report:
      _target_: museum.jobs.callbacks.SweepReport
  run:
    dir: outputs/runs/${now:%Y-%m-%d}/${now:%H-%M-%S}${museum_suffix:${hydra.job.override_dirname}}
  sweep:
    dir: outputs/multirun/${now:%Y-%m-%d}/${now:%H-%M-%S}
    subdir: ${hydra.job.num}_${hydra.job.override_dirname}
  job:
    chdir: false
    config:
      override_dirname:
        exclude_keys: [experiment, launcher, workers, progress, resume, episodes, steps, record, tracking,
          tracking.name, tracking.uri, tracking.experiment, tracking.log_episodes]
