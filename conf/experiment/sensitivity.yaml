# @package _global_
# How the simplest-scenario claims move with what the paper left open (one parameter at a time is
# the usual reading; this grid is small enough to run whole). Run: python -m museum.run -m experiment=sensitivity
defaults:
  - override /scenario: simplest
episodes: 30
steps: 20000
hydra:
  sweeper:
    params:
      team: homogeneous,heterogeneous
      mode: sel50,learn,learn_nc
      scenario.robot_sense_radius: 1.0,1.25,1.5,2.0
