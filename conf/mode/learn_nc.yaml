# The learning controller without the coordination rule.
defaults:
  - /schema/mode/learn@_here_
  - _self_
name: learn
coordination: false
