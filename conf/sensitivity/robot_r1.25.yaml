# @package _global_
# Sensitivity: robot_sense_radius = 1.25, everything else at its default.
tag: robot_sense_radius
scenario:
  robot_sense_radius: 1.25
