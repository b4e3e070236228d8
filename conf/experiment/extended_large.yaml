# @package _global_
# Beyond the paper: the extended scenario at 12-96 robots, at its density (12 robots on 6 m x 6 m) with
# n / 4 targets; the report draws it as Fig. 4 and Fig. 5 at scale.
# Run: python -m museum.run -m experiment=extended_large
episodes: 30
steps: 20000
hydra:
  sweeper:
    params:
      scenario: large12,large24,large48,large96
      mode: apf,all80,sel50,learn
