# An outside policy (museum.jobs.policy). Which one, and how it acts, is the top-level `policy` section, so a
# sweep over modes can set it: policy.factory=PKG.MODULE:FACTORY, where FACTORY(env) returns a callable
# from the agents' observations to their actions; [policy.checkpoint=PATH]
# [policy.action_type=discrete|velocity] [policy.observation_type=paper|local] [policy.decision_steps=N].
defaults:
  - /schema/mode/policy@_here_
  - _self_
name: policy
