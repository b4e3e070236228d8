# @package _global_
# Sensitivity: alpha = 0.5, everything else at its default.
tag: alpha
learn:
  alpha: 0.5
