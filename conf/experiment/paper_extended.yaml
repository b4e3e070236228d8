# @package _global_
# The paper's extended scenario (Fig. 4, Fig. 5): 6 m, 3 targets, 3-12 robots, homogeneous team.
# Run: python -m museum.run -m experiment=paper_extended
defaults:
  - override /scenario: extended
episodes: 30
steps: 20000
hydra:
  sweeper:
    params:
      scenario.n_robots: 3,6,9,12
      mode: apf,all80,sel50,learn
