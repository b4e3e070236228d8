# @package _global_
# SPEC.md read literally (the prototype's model): one sensing radius, velocity clamp, weights 0.2/1/3.
behaviour:
  motion_law: clamp
scenario:
  robot_sense_radius: null
learn:
  weights: [0.2, 1.0, 3.0]
