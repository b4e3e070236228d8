# @package _global_
# Sensitivity: alpha = 0.1, everything else at its default.
tag: alpha
learn:
  alpha: 0.1
