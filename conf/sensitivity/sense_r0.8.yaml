# @package _global_
# Sensitivity: sense_radius = 0.8, everything else at its default.
tag: sense_radius
scenario:
  sense_radius: 0.8
