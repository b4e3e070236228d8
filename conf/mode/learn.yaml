# The paper's learning controller; its parameters are the top-level `learn` node.
defaults:
  - /schema/mode/learn@_here_
  - _self_
name: learn
coordination: true
