"""Every registered extension has what docs/extending.md says it needs: a controller (``MODE_SCHEMAS``) and a
target motion model (``TARGET_MOTIONS``) their config file and their twin tests, a metric (``METRIC_NAMES``)
its value from both of its computations, a log topic (``TOPICS``) its place among what the reader reads.
Each registration is the one list the others derive from; this file fails when something was left out."""

import numpy as np
import pytest
import yaml

from museum.config import CONF_DIR, KERNEL_MODES, MODE_SCHEMAS, MODES, OUTSIDE_MODES, TARGET_MOTIONS
from tests.model import test_kernel, test_twins


def parametrised_values(module, argname: str) -> set:
    """Every value that some test of ``module`` is parametrised with for ``argname``."""
    values = set()
    for test in vars(module).values():
        for mark in getattr(test, "pytestmark", []):
            if mark.name == "parametrize" and mark.args[0] == argname:
                values |= set(mark.args[1])
    return values


def option_file(group: str, name: str) -> dict:
    path = CONF_DIR / group / f"{name}.yaml"
    assert path.is_file(), f"{name} is registered but has no {path.relative_to(CONF_DIR.parent)}"
    return yaml.safe_load(path.read_text())


@pytest.mark.parametrize("mode", MODES)
def test_every_controller_has_its_config_file_naming_its_schema(mode):
    conf = option_file("mode", mode)
    schema = MODE_SCHEMAS[mode].__name__.removesuffix("Mode").lower()
    assert conf["name"] == mode and f"/schema/mode/{schema}@_here_" in conf["defaults"]


def test_every_compiled_controller_has_twin_tests():
    """The twin tests run each through both twins (the reference raises for a mode it lacks)."""
    for module in (test_kernel, test_twins):
        assert set(KERNEL_MODES) <= parametrised_values(module, "mode"), module.__name__
    assert set(OUTSIDE_MODES).isdisjoint(KERNEL_MODES) and set(MODES) == {*KERNEL_MODES, *OUTSIDE_MODES}


@pytest.mark.parametrize("motion", TARGET_MOTIONS)
def test_every_motion_model_has_its_config_file(motion):
    assert option_file("targets", motion)["motion"] == motion


def test_every_motion_model_has_twin_tests():
    for module in (test_kernel, test_twins):
        assert set(TARGET_MOTIONS) <= parametrised_values(module, "motion"), module.__name__


def test_every_metric_comes_from_the_kernels_sums_and_from_the_logged_masks():
    from museum.model.metrics import METRIC_NAMES, N_SUMS, episode_metrics, metrics_from_sums

    masks = np.array([[[1], [3]], [[0], [2]]], dtype=np.uint32)  # 2 steps, 2 robots, 2 targets
    assert tuple(episode_metrics(masks, 2)) == METRIC_NAMES
    assert tuple(metrics_from_sums(np.zeros(N_SUMS), 2)) == METRIC_NAMES


def test_every_metric_summarises_a_job_in_the_catalog_and_mlflow():
    from museum.files.stored import JOB_METRICS
    from museum.model.metrics import METRIC_NAMES

    assert JOB_METRICS == (*METRIC_NAMES, "weight_diff_level")


def test_every_log_topic_is_full_rate_or_read_by_the_analysis():
    from museum.logs.schemas import FULL_RATE_TOPICS, LIGHT_TOPICS, TOPICS

    assert sorted(TOPICS) == sorted({*FULL_RATE_TOPICS, *LIGHT_TOPICS})
    assert not set(FULL_RATE_TOPICS) & set(LIGHT_TOPICS)


def _other_values(f, value):
    """Two values of config field ``f`` other than ``value``, within its declared range."""
    if isinstance(value, bool):
        return [not value]
    rng = f.metadata["range"]
    high = rng.high if rng.high < 1e9 else 2 * abs(value) + 1
    up, down = (value + high) / 2, (value + rng.low) / 2 if rng.low > -1e9 else value - 1
    if rng.integer or isinstance(value, int):
        up, down = value + 1, value - 1
    return [up, down]


def test_every_kernel_parameter_is_named_as_its_config_field_or_says_how_it_is_computed():
    """One name per parameter: a kernel parameter is its config field's name (``targets.speed`` as
    ``target_speed``), or in ``COMPUTED_PARAMS`` with its computation. And that field, changed alone, moves
    that parameter alone: no two fields reach each other's parameters."""
    import dataclasses

    from museum.config import SECTIONS, AdjustMode, Config, ConfigError, LearnMode
    from museum.model.episode import kernel_params
    from museum.model.kernel_data import COMPUTED_PARAMS, KernelParams

    names = {
        f.name: (section, f, None) for section, schema in SECTIONS.items() for f in dataclasses.fields(schema)
    }
    names |= {f"target_{f.name}": ("targets", f, None) for f in dataclasses.fields(SECTIONS["targets"])}
    for schema in (AdjustMode, LearnMode):
        names |= {f.name: ("mode", f, schema) for f in dataclasses.fields(schema) if f.name != "name"}
    unnamed = [p for p in KernelParams._fields if p not in names and p not in COMPUTED_PARAMS]
    assert not unnamed, (
        f"kernel parameters with no config field of their name and no COMPUTED_PARAMS entry: {unnamed}"
    )
    assert not set(COMPUTED_PARAMS) - set(KernelParams._fields), "COMPUTED_PARAMS names no kernel parameter"
    checked = []
    for param in KernelParams._fields:
        if param in COMPUTED_PARAMS:
            continue
        section, f, mode_schema = names[param]  # a mode's field: a config of that mode
        base = Config(mode=AdjustMode(name="all") if mode_schema is AdjustMode else LearnMode())
        holder = base.mode if section == "mode" else getattr(base, section)
        for value in _other_values(f, getattr(holder, f.name)):
            try:
                moved = dataclasses.replace(holder, **{f.name: value})
                cfg = dataclasses.replace(base, **{section: moved})
            except ConfigError:
                continue
            before, after = kernel_params(base)._asdict(), kernel_params(cfg)._asdict()
            changed = [k for k in before if before[k] != after[k]]
            assert changed == [param] and after[param] == value, f"{section}.{f.name} moved {changed}"
            checked.append(param)
            break
    assert len(checked) == len(KernelParams._fields) - len(COMPUTED_PARAMS), set(KernelParams._fields) - set(
        checked
    )
