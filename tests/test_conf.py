"""Every file of the real conf/ composes with Hydra's compose API into a valid Config (as
lightning-hydra-template tests its configs): each option of each group, and each experiment preset."""

import importlib.util

import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from museum.config import CONF_DIR, from_dict, register_configs

SKIP = {"hydra", "sensitivity"}  # Hydra's own settings; sensitivity variants are composed by their preset
OPTIONS = sorted(
    (group.name, option.stem)
    for group in CONF_DIR.iterdir()
    if group.is_dir() and group.name not in SKIP
    for option in group.glob("*.yaml")
)


def task(cfg) -> dict:
    """The task's part of a composed config, resolved (Hydra's own part needs a running job)."""
    tree = OmegaConf.to_container(cfg, resolve=False)
    tree.pop("hydra", None)
    return OmegaConf.to_container(OmegaConf.create(tree), resolve=True)


# launcher presets whose Hydra plugin is an extra (pyproject: slurm, ray)
PLUGINS = {
    "ray": "hydra_ray_launcher",
    "slurm": "hydra_submitit_launcher",
    "submitit_local": "hydra_submitit_launcher",
}


@pytest.fixture(scope="module")
def hydra_conf():
    register_configs()
    with initialize_config_dir(config_dir=str(CONF_DIR.resolve()), version_base=None):
        yield


def test_the_group_list_is_the_conf_tree():
    groups = {g for g, _ in OPTIONS}
    assert groups == {
        "experiment",
        "launcher",
        "mode",
        "model",
        "record",
        "scenario",
        "targets",
        "team",
        "tracking",
    }


@pytest.mark.parametrize("group, option", OPTIONS, ids=[f"{g}={o}" for g, o in OPTIONS])
def test_every_option_composes_into_a_valid_config(hydra_conf, group, option):
    plugin = PLUGINS.get(option) if group == "launcher" else None
    if plugin and importlib.util.find_spec(f"hydra_plugins.{plugin}") is None:
        pytest.skip(f"launcher={option} needs its extra (hydra_plugins.{plugin}); make installs it")
    cfg = compose(
        "config", overrides=[f"{group}={option}"], return_hydra_config=group in ("launcher", "experiment")
    )
    config = from_dict(task(cfg))
    if group == "mode":
        assert config.mode.name in option or option in ("all95", "all80", "sel10", "sel50", "learn_nc")
    if group == "experiment":
        params = cfg.hydra.sweeper.params
        assert params, f"experiment={option} sweeps nothing"
        for key, values in params.items():  # every job of the sweep composes too
            for value in str(values).split(","):
                job = compose("config", overrides=[f"experiment={option}", f"{key}={value}"])
                from_dict(task(job))


def test_every_target_motion_model_has_its_conf_file_and_kernel_code():
    from museum.config import TARGET_MOTIONS
    from museum.config import compose as museum_compose
    from museum.model.kernel_data import MOTION_CODES

    files = {p.stem for p in (CONF_DIR / "targets").glob("*.yaml")}
    assert files == set(TARGET_MOTIONS) == set(MOTION_CODES)
    for name in TARGET_MOTIONS:
        assert museum_compose([f"targets={name}"]).targets.motion == name
