# Pure potential field: attraction weight 1 always.
defaults:
  - /schema/mode/apf@_here_
  - _self_
name: apf
