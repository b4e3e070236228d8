# @package _global_
# Sensitivity: target_speed = 0.15, everything else at its default.
tag: target_speed
targets:
  speed: 0.15
