# @package _global_
# Sensitivity: freeze_margin = 0.4, everything else at its default.
tag: freeze_margin
learn:
  freeze_margin: 0.4
