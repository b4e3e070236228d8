# All-adjust heuristic: every robot that sees another robot on its target decreases its weight by ratio.
defaults:
  - /schema/mode/adjust@_here_
  - _self_
name: all
ratio: 0.8
