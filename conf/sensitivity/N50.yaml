# @package _global_
# Sensitivity: reselect_steps = 50, everything else at its default.
tag: reselect_steps
learn:
  reselect_steps: 50
