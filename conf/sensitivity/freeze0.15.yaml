# @package _global_
# Sensitivity: freeze_margin = 0.15, everything else at its default.
tag: freeze_margin
learn:
  freeze_margin: 0.15
