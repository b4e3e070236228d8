# The paper's selective-adjust arm with ratio 0.5 (a named preset so sweeps can list paper arms).
defaults:
  - /schema/mode/adjust@_here_
  - _self_
name: selective
ratio: 0.5
