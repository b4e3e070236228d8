# @package _global_
# The paper's simplest scenario (Fig. 2, Fig. 3): 4 m, 1 target, 2 robots; both teams; every arm.
# Run: python -m museum.run -m experiment=paper_simplest
defaults:
  - override /scenario: simplest
episodes: 30
steps: 20000
hydra:
  sweeper:
    params:
      team: homogeneous,heterogeneous
      mode: apf,all95,all80,sel10,sel50,learn,learn_nc
