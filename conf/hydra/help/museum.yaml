# `museum-run --help` (or python -m museum.run --help). tests/test_package.py checks that every
# user-facing group and option in conf/ is listed here and no schema group is.
app_name: museum-run
header: |
  museum-run: run the episodes of one configuration of the museum problem (several robots, no
  communication, tracking moving targets), or with -m a sweep of them. Each episode is logged to MCAP;
  a job dir holds episodes/ep_<k>.mcap, summary.csv and job.json. The model: docs/spec.md.
footer: |
  Examples:
    museum-run mode=selective mode.ratio=0.1 team=heterogeneous
    museum-run scenario=extended scenario.n_robots=6 mode=learn episodes=10 seed=3
    museum-run -m mode=learn,apf,all,selective                 # a sweep, one job per mode
    museum-run -m experiment=paper_simplest launcher=joblib
    museum-run --cfg job                                       # print the composed config
  Shell completion: eval "$$(museum-run -sc install=bash)"
  Once after installing: museum-run --warm (compiles the simulator for this machine, about a minute)
  Hydra's own options: museum-run --hydra-help
template: |
  ${hydra.help.header}
  Config groups (group=option):
    mode        apf          pure potential field (weight 1 always)
                all          all-adjust heuristic (mode.ratio, default 0.8)
                all95, all80 the paper's all-adjust arms (ratio 0.95, 0.8)
                selective    selective-adjust heuristic (mode.ratio, default 0.5)
                sel10, sel50 the paper's selective-adjust arms (ratio 0.1, 0.5)
                learn        the learning controller with coordination (default)
                learn_nc     the learning controller without coordination
                policy       an outside policy: policy.factory=PKG.MODULE:FACTORY (museum.jobs.policy)
    team        homogeneous (default), heterogeneous (robot 0 is 30% faster)
    scenario    simplest (4 m, 1 target, 2 robots; default), extended (6 m, 3 targets, 12 robots),
                large12, large24, large48, large96 (the extended density at 12-96 robots, n / 4 targets)
    targets     random_walk (default), evasive (flee robots), waypoints (visit exhibits), straight
    record      mcap (default), mcap_rerun (also a native .rrd), events (no full-rate state), none (no logs)
    model       calibrated (default), literal (the base model of docs/spec.md)
    launcher    local (default), joblib (parallel processes), submitit_local (SLURM's code path here),
                slurm (submitit), ray (RAY_ADDRESS, a running `ray start`, or a local Ray)
    experiment  paper_simplest, paper_extended (the paper's sweeps), sensitivity (one parameter at a time),
                extended_large (12-96 robots, beyond the paper)

  Most useful fields (every number of the model is one; ranges in museum/config.py):
    episodes=30 steps=20000 seed=0     episodes per job, steps per episode; episode k depends on (seed, k)
    workers=0                          worker processes (0 = one per core)
    resume=true                        keep complete logs of this same configuration in the job dir
    scenario.n_robots, scenario.n_targets, scenario.arena, scenario.sense_radius, scenario.robot_speed
    mode.ratio, mode.decay, mode.coordination
    learn.alpha, learn.gamma, learn.weights=[0.1,1,3], learn.reselect_steps, learn.freeze_margin
    targets.speed, targets.evade_radius, targets.exhibits, team.lead_speed_factor, team.speed_factors=[1.3,1]
    mechanisms (docs/model.md, off by default): behaviour.max_accel, behaviour.max_turn_rate,
    behaviour.contact_push, learn.tracking_credit=first, learn.reselect_speed_exponent
    record.pose_every, tag=NAME
    hydra.run.dir=DIR, hydra.sweep.dir=DIR  where a run or sweep writes

  ${hydra.help.footer}
