# @package _global_
# The model this project calibrated so that the paper's claims hold (docs/model.md says why).
behaviour:
  full_speed_force: 0.0
scenario:
  robot_sense_radius: 1.5
learn:
  weights: [0.1, 1.0, 3.0]
  time_unit: 100.0  # "track target time" in ms: TT, NR, WT per step x 100; SC unchanged
  freeze_min_updates: 10  # freeze only once every action of the state has been tried 10 times
  alpha: 0.3  # the learners follow each other's changing policies faster (not in the paper)
