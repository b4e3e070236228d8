"""``python -m pipelines.marl --out DIR [--preset velocity|discrete] [--agent-steps N] [overrides ...]``:
a deep multi-agent baseline on the museum world -- parameter-shared PPO (stable-baselines3 through
SuperSuit: every robot is one environment of a vector, all sharing one network), from the ``marl`` extra
(``pip install -e ".[marl]"``) -- trained, then evaluated through ``mode=policy`` on the paper's seeds, so
that its episodes are logged and reported like every other arm.

The robots see the ``local`` observation (offsets of the sensed targets and robots, their own velocity);
a preset fixes the action type and its training:

- ``velocity``: a 2-D velocity every 10 steps (1 s), the MPE way of acting;
- ``discrete``: one of ``learn.weights`` every 50 steps, the paper's way (the behaviour network steers).

Training episodes are those of seed ``seed + TRAIN_SEED_OFFSET``, never the evaluation's. ``DIR`` holds:

- ``train.json``: what is trained (preset, overrides, hyperparameters, library versions), and then how far;
- ``checkpoints/step_<agent-steps>.zip`` every ``--checkpoint-every`` agent-steps, written atomically; a
  rerun of the same command resumes from the last (from its weights and optimizer state: not bit for bit
  the run that was not stopped), and a rerun of another configuration into the same DIR is refused;
- ``curve.csv``: waste, tracking and busy robots of every training episode, by agent-steps;
- ``policy.zip``: the final policy; ``eval/<digest>/``: the evaluation's job dir (``--episodes`` episodes of
  ``mode=policy policy.factory=museum.pipelines.marl:ppo_policy policy.checkpoint=DIR/policy.zip``, named by
  the policy's digest, as its report arm ``policy:ppo_policy@<digest>`` is), which ``python -m
  analysis.report`` reads beside the built-in modes' runs.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

PRESETS: dict[str, dict] = {
    "velocity": {"action_type": "velocity", "decision_steps": 10, "agent_steps": 600_000},
    "discrete": {"action_type": "discrete", "decision_steps": 50, "agent_steps": 300_000},
}
"""what each preset trains: its action type, the steps each action is held for, and how long"""
PPO_SETTINGS = {"n_steps": 1024, "batch_size": 256, "learning_rate": 3e-4, "gamma": 0.99, "ent_coef": 0.0}
"""stable-baselines3 PPO's settings here (the rest are its defaults); n_steps per robot: a training runs
whole rollouts of n_steps x robots agent-steps, to the first multiple at or above its agent-steps"""
INSTALL_MARL = 'install it with pip install -e ".[marl]" (or pip install "museum[marl]")'
"""how to get the marl extra, in every message that needs it"""
TRAIN_SEED_OFFSET = 1_000_003
"""training episodes come from seed + this: the evaluation's episodes (seed, 0..) are never trained on"""
CHECKPOINT = "checkpoints/step_{:012d}.zip"


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m pipelines.marl", description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, required=True, help="the training's folder (resumed when it exists)")
    ap.add_argument("--preset", choices=sorted(PRESETS), default="velocity", help="action type and training")
    ap.add_argument("--agent-steps", type=int, default=None, help="training length (default: the preset's)")
    ap.add_argument("--checkpoint-every", type=int, default=50_000, help="agent-steps between checkpoints")
    ap.add_argument("--episodes", type=int, default=30, help="evaluation episodes (0: no evaluation)")
    ap.add_argument("--seed", type=int, default=0, help="the network's initial weights and sampling")
    ap.add_argument("--progress", action=argparse.BooleanOptionalAction, default=True)
    ap.add_argument("overrides", nargs="*", help="museum config overrides, e.g. team=heterogeneous")
    return ap


def _fail(text: str) -> int:
    print(f"pipelines.marl: {text}", file=sys.stderr)
    return 2


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    for name in ("agent_steps", "checkpoint_every", "episodes"):
        value = getattr(args, name)
        if value is not None and value < (0 if name == "episodes" else 1):
            return _fail(f"--{name.replace('_', '-')}={value} is not allowed; give an integer >= "
                         f"{0 if name == 'episodes' else 1}.")  # fmt: skip
    try:
        import stable_baselines3  # noqa: F401
        import supersuit  # noqa: F401
    except ImportError as err:
        return _fail(f"the deep-MARL baseline needs the marl extra ({err}); {INSTALL_MARL}.")
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    from museum.config import ConfigError
    from museum.files.atomic import os_error_text
    from museum.jobs.job import JobError

    try:
        return run(args)
    except (ConfigError, HydraException, OmegaConfBaseException) as err:  # an override or its value
        return _fail(str(err).strip().splitlines()[0])
    except JobError as err:  # the evaluation's: a policy that failed, a job dir that cannot take it
        print(f"pipelines.marl: {err}", file=sys.stderr)
        return 1
    except OSError as err:  # a full or read-only disk
        print(f"pipelines.marl: {os_error_text(err)}; the checkpoints written are kept, and the same command "
              "resumes from it.", file=sys.stderr)  # fmt: skip
        return 1
    except KeyboardInterrupt:
        print("pipelines.marl: stopped; the last checkpoint is kept, and the same command resumes from it.",
              file=sys.stderr)  # fmt: skip
        return 130


def training_spec(args: argparse.Namespace) -> dict:
    """Everything that fixes what the training makes: a rerun resumes only on the same."""
    import stable_baselines3
    import supersuit
    import torch

    preset = PRESETS[args.preset]
    return {
        "preset": args.preset,
        **{k: v for k, v in preset.items() if k != "agent_steps"},
        "agent_steps": args.agent_steps or preset["agent_steps"],
        "overrides": list(args.overrides),
        "seed": args.seed,
        "ppo": PPO_SETTINGS,
        "versions": {
            "stable-baselines3": stable_baselines3.__version__,
            "supersuit": supersuit.__version__,
            "torch": torch.__version__,
        },  # fmt: skip
    }


def train_env(cfg, spec: dict):
    """The vector of the robots of ``cfg``'s world (one environment each, for one shared network)."""
    from dataclasses import replace

    import supersuit as ss

    from museum.env import parallel_env

    env = parallel_env(replace(cfg, seed=cfg.seed + TRAIN_SEED_OFFSET), action_type=spec["action_type"],
                       observation_type="local", decision_steps=spec["decision_steps"])  # fmt: skip
    vec = ss.pettingzoo_env_to_vec_env_v1(env)
    return ss.concat_vec_envs_v1(vec, 1, num_cpus=0, base_class="stable_baselines3")


def run(args: argparse.Namespace) -> int:
    import torch

    from museum.config import compose
    from museum.files.atomic import write_atomic

    torch.set_num_threads(1)  # small networks: one thread is fastest; the evaluation's workers share cores
    out: Path = args.out
    spec = training_spec(args)
    cfg = compose([*args.overrides, "record=none", "progress=false"])
    record = out / "train.json"
    if record.exists():  # the same training, maybe to more agent-steps, resumes; another is refused
        before = json.loads(record.read_text()).get("spec", {})
        changed = sorted(k for k in spec if k != "agent_steps" and before.get(k) != spec[k])
        if changed:
            return _fail(f"{out} holds a training of another configuration (differing in {', '.join(changed)}); "
                         "give another --out, or the same options to resume it.")  # fmt: skip
    out.mkdir(parents=True, exist_ok=True)
    write_atomic(record, json.dumps({"spec": spec}, indent=1).encode())
    started = time.perf_counter()
    model = train(cfg, spec, out, args.checkpoint_every, args.progress)
    final = out / "policy.zip"
    _save_atomic(model, final)
    done = {"spec": spec, "agent_steps_done": model.num_timesteps, "seconds": time.perf_counter() - started}
    write_atomic(record, json.dumps(done, indent=1).encode())
    print(f"pipelines.marl: trained {spec['preset']} PPO for {model.num_timesteps} agent-steps: {final}")
    if args.episodes:
        evaluate(args, spec, final)
    return 0


def _save_atomic(model, path: Path) -> None:
    """``model`` saved to ``path`` whole or not at all (a stop while saving leaves the last file as it was)."""
    import os

    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")  # a suffix of its own: SB3 adds none
    model.save(tmp)
    os.replace(tmp, path)


def last_checkpoint(out: Path) -> Path | None:
    found = sorted((out / "checkpoints").glob("step_*.zip"))
    return found[-1] if found else None


def train(cfg, spec: dict, out: Path, checkpoint_every: int, progress: bool):
    """PPO trained to ``spec["agent_steps"]``, from the last checkpoint in ``out`` when there is one."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.utils import set_random_seed

    set_random_seed(spec["seed"])
    vec = train_env(cfg, spec)
    start = last_checkpoint(out)
    if start is not None:
        model = PPO.load(start, env=vec, device="cpu")
        print(f"pipelines.marl: resuming from {start} ({model.num_timesteps} agent-steps)", file=sys.stderr)
    else:
        model = PPO("MlpPolicy", vec, device="cpu", verbose=0, seed=None, **PPO_SETTINGS)
    from stable_baselines3.common.logger import Logger

    model.set_logger(Logger(None, []))  # nothing to log: the default makes an empty folder in /tmp each run
    remaining = spec["agent_steps"] - model.num_timesteps
    if remaining > 0:
        callback = training_recorder(
            out, spec["agent_steps"], checkpoint_every, progress, model.num_timesteps
        )
        try:
            model.learn(remaining, callback=callback, reset_num_timesteps=start is None)
        finally:
            callback.close()
    return model


def training_recorder(out: Path, total: int, every: int, progress: bool, done: int):
    """A callback of ``model.learn``: progress (a bar on a terminal, plain lines otherwise), a row of
    ``curve.csv`` at the end of every training episode, and a checkpoint every ``every`` agent-steps."""
    from stable_baselines3.common.callbacks import BaseCallback

    from museum.jobs.job import Progress

    class TrainingRecorder(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.next_checkpoint = (done // every + 1) * every
            self.bar = Progress(total, "PPO", progress, unit="agent-steps")
            self.bar.update(done)
            self.curve = out / "curve.csv"
            if not self.curve.exists():
                self.curve.write_text("agent_steps,waste_pct,track_pct,busy_robots\n")
            self.last = done

        def _on_step(self) -> bool:
            now = self.num_timesteps
            self.bar.update(now - self.last)
            self.last = now
            if self.locals["dones"][0]:  # every robot's episode ends together; robot 0's info has the metrics
                info = self.locals["infos"][0]
                with open(self.curve, "a") as stream:
                    stream.write(f"{now},{info['waste_pct']},{info['track_pct']},{info['busy_robots']}\n")
            if now >= self.next_checkpoint:
                _save_atomic(self.model, out / CHECKPOINT.format(now))
                self.next_checkpoint += every
            return True

        def close(self) -> None:
            self.bar.close()

    return TrainingRecorder()


def evaluate(args: argparse.Namespace, spec: dict, policy: Path) -> Path:
    """``--episodes`` episodes of the trained policy through mode=policy, into ``out/eval/<digest>``: the
    first 8 hex digits of the policy's SHA-256, as its arm in the report says (a longer training is another
    policy, evaluated beside the first). Returns that job dir."""
    from museum.config import checkpoint_sha256, compose
    from museum.jobs.job import format_table, run_job

    policy = policy.resolve()  # the job's config names it wherever the job is resumed from
    cfg = compose([*args.overrides, "mode=policy", "policy.factory=museum.pipelines.marl:ppo_policy",
                   f"policy.checkpoint={policy}", f"policy.action_type={spec['action_type']}",
                   "policy.observation_type=local", f"policy.decision_steps={spec['decision_steps']}",
                   f"episodes={args.episodes}", f"progress={str(args.progress).lower()}"])  # fmt: skip
    job_dir = args.out / "eval" / checkpoint_sha256(str(policy))[:8]
    rows = run_job(cfg, job_dir)
    print(f"\n{job_dir}\n{format_table(rows)}")
    return job_dir


_MODELS: dict = {}


def ppo_policy(env, checkpoint: str):
    """mode=policy's factory of a policy trained here: the network of ``checkpoint``, deterministic (its
    mean action), one batch for all the robots."""
    import numpy as np

    try:
        import torch
        from stable_baselines3 import PPO
    except ImportError as err:
        raise ImportError(
            f"a policy of pipelines.marl needs the marl extra ({err}); {INSTALL_MARL}"
        ) from None
    from museum.config import checkpoint_sha256

    torch.set_num_threads(1)

    key = checkpoint_sha256(checkpoint)
    if key not in _MODELS:
        _MODELS[key] = PPO.load(checkpoint, device="cpu")
    model = _MODELS[key]

    def policy(observations: dict) -> dict:
        agents = list(observations)
        actions, _ = model.predict(np.stack([observations[a] for a in agents]), deterministic=True)
        return dict(zip(agents, actions, strict=True))

    return policy


def cli() -> None:
    sys.exit(main())


if __name__ == "__main__":
    cli()
