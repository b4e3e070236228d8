# @package _global_
# The model this project calibrated so that the paper's claims hold (docs/model.md says why).
behaviour:
  motion_law: direction
scenario:
  robot_sense_radius: 1.5
learn:
  weights: [0.1, 1.0, 3.0]
