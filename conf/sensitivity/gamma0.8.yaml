# @package _global_
# Sensitivity: gamma = 0.8, everything else at its default.
tag: gamma
learn:
  gamma: 0.8
