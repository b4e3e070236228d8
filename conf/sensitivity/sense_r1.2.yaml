# @package _global_
# Sensitivity: sense_radius = 1.2, everything else at its default.
tag: sense_radius
scenario:
  sense_radius: 1.2
