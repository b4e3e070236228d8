# An outside policy (museum.policy): mode.policy=PKG.MODULE:FACTORY, where FACTORY(env) returns a callable
# from the agents' observations to their actions; [mode.checkpoint=PATH] [mode.action_type=discrete|velocity]
# [mode.observation_type=paper|local] [mode.decision_steps=N].
defaults:
  - /schema/mode/policy@_here_
  - _self_
name: policy
