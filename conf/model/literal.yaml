# @package _global_
# The base model of docs/spec.md ("SPEC"): one sensing radius, velocity clamp v_max * F / max(|F|, 1), weights 0.2/1/3.
behaviour:
  full_speed_force: 1.0
scenario:
  robot_sense_radius: null
learn:
  weights: [0.2, 1.0, 3.0]
  time_unit: 1.0
  freeze_min_updates: 0
  alpha: 0.1
