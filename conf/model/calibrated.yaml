# @package _global_
# The model this project calibrated so that the paper's claims hold (docs/model.md says why).
behaviour:
  full_speed_force: 0.0
scenario:
  robot_sense_radius: 1.5
learn:
  weights: [0.1, 1.0, 3.0]
