# @package _global_
# Sensitivity: robot_speed = 0.3, everything else at its default.
tag: robot_speed
scenario:
  robot_speed: 0.3
