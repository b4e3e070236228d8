"""Every numeric field has one declared range, stated in its docstring and checked by validate;
the identity of a configuration is what fixes an episode's log."""

import ast
import dataclasses
import math
from pathlib import Path

import pytest

import museum.config as C
from museum.config import (
    AdjustMode,
    Config,
    ConfigError,
    LearnConfig,
    LearnMode,
    ScenarioConfig,
    identity,
    identity_diff,
    identity_hash,
    validate,
)

SCHEMAS = [C.ScenarioConfig, C.TargetsConfig, C.TeamConfig, C.BehaviourConfig, C.AdjustMode, C.LearnConfig,
           C.RecordConfig, C.Config]  # fmt: skip


def attribute_docstrings() -> dict[tuple[str, str], str]:
    tree = ast.parse(Path(C.__file__).read_text())
    docs = {}
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            for a, b in zip(node.body, node.body[1:], strict=False):
                if (
                    isinstance(a, ast.AnnAssign)
                    and isinstance(b, ast.Expr)
                    and isinstance(b.value, ast.Constant)
                ):
                    docs[(node.name, a.target.id)] = " ".join(b.value.value.split())
    return docs


@pytest.mark.parametrize("schema", SCHEMAS, ids=lambda s: s.__name__)
def test_every_numeric_field_states_its_declared_range(schema):
    docs = attribute_docstrings()
    hints = {f.name: f for f in dataclasses.fields(schema)}
    for name, f in hints.items():
        kind = str(f.type)
        if ("int" in kind or "float" in kind) and "bool" not in kind:
            assert "range" in f.metadata, f"{schema.__name__}.{name} has no declared range"
        if "range" in f.metadata:
            assert f.metadata["range"].interval() in docs[(schema.__name__, name)], (
                f"{schema.__name__}.{name}"
            )


def test_range_checks_exactly_at_the_bounds():
    r = C.Range(0, 1, low_open=True)
    r.check("x", 1)
    r.check("x", 1e-300)
    for bad in (0, 0.0, 1.0000001, math.nan, math.inf, True, "1"):
        with pytest.raises(ConfigError, match="x="):
            r.check("x", bad)
    i = C.Range(1, 32, integer=True)
    i.check("n", 32)
    for bad in (33, 0, 1.0, 2**200):
        with pytest.raises(ConfigError):
            i.check("n", bad)


def test_python_config_is_validated_on_build_and_in_run_job():
    with pytest.raises(ConfigError, match="mode.ratio"):
        Config(mode=AdjustMode(name="all", ratio=1.5))
    cfg = Config(mode=LearnMode())
    cfg.learn.weights = [1.0, math.nan]
    with pytest.raises(ConfigError, match=r"learn.weights\[1\]"):
        validate(cfg)


def test_too_many_learning_states_for_a_byte_is_refused():
    with pytest.raises(ConfigError, match="256"):
        Config(mode=LearnMode(), learn=LearnConfig(max_targets_state=3, max_robots_state=64))
    Config(mode=LearnMode(), learn=LearnConfig(max_targets_state=3, max_robots_state=63))  # 4 x 64 = 256


def test_identity_ignores_how_a_job_runs_and_sees_everything_else():
    base = Config(mode=LearnMode())
    h = identity_hash(identity(base))
    for change in (dict(episodes=3), dict(workers=2), dict(progress=False), dict(resume=False)):
        assert identity_hash(identity(dataclasses.replace(base, **change))) == h, change
    assert (
        identity_hash(identity(Config(mode=LearnMode(), scenario=ScenarioConfig(arena=4)))) == h
    )  # 4 == 4.0
    for key, value in identity(base).items():  # every field in the identity changes the hash
        ident = identity(base)
        ident[key] = (not value) if isinstance(value, bool) else [value] if value is not None else 1
        assert identity_hash(ident) != h, key
    assert {"seed", "steps", "tag", "learn.alpha", "record.pose_every"} <= set(identity(base))


def test_identity_diff_names_fields_and_values():
    a = identity(Config(mode=LearnMode()))
    b = identity(
        Config(mode=LearnMode(), learn=LearnConfig(alpha=0.9), scenario=ScenarioConfig(sense_radius=1.4))
    )
    assert identity_diff(a, b) == "learn.alpha 0.3 -> 0.9, scenario.sense_radius 1.0 -> 1.4"


def test_compose_works_inside_an_initialized_hydra_and_leaves_it_as_it_was():
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    from museum.config import CONF_DIR, compose

    with initialize_config_dir(config_dir=str(CONF_DIR), version_base=None):
        outer = GlobalHydra.instance().hydra
        assert compose(["targets=straight"]).targets.motion == "straight"
        assert GlobalHydra.instance().hydra is outer
    assert not GlobalHydra.instance().is_initialized()
