# @package _global_
# How the simplest-scenario claims move with each parameter the paper left open, one at a time
# (sensing radii, speeds, reselect interval N, alpha, gamma, freeze threshold); the report plots them.
# Run: python -m museum.run -m experiment=sensitivity   (17 variants x 3 arms x 2 teams = 102 jobs)
defaults:
  - override /scenario: simplest
episodes: 30
steps: 20000
hydra:
  sweeper:
    params:
      team: homogeneous,heterogeneous
      mode: sel50,learn,learn_nc
      +sensitivity: base,sense_r0.8,sense_r1.2,robot_r1.25,robot_r2.0,speed0.15,speed0.3,target0.05,target0.15,N50,N200,alpha0.1,alpha0.5,gamma0.8,gamma0.95,freeze0.15,freeze0.4
