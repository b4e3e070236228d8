# @package _global_
# Jobs in parallel local processes (hydra-joblib-launcher); one worker per job so cores are not
# oversubscribed. python -m museum.run -m launcher=joblib mode=apf,all,selective,learn
defaults:
  - override /hydra/launcher: joblib
workers: 1
hydra:
  launcher:
    n_jobs: -1
