# The paper's all-adjust arm with ratio 0.8 (a named preset so sweeps can list paper arms).
defaults:
  - /schema/mode/adjust@_here_
  - _self_
name: all
ratio: 0.8
