# Selective-adjust heuristic: only the robot farther from the shared target decreases, by ratio.
defaults:
  - /schema/mode/adjust@_here_
  - _self_
name: selective
ratio: 0.5
