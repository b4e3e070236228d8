"""``python -m museum.run``: run the episodes of one configuration (or, with -m, a sweep of them).

The Hydra entry point is thin: it turns the composed config into a validated ``Config`` and calls
``museum.job.run_job``, the plain function the tests call.
"""

from __future__ import annotations

import logging
import sys
from pathlib import Path

import hydra
from omegaconf import DictConfig, OmegaConf

from museum.config import ConfigError, from_dict, register_configs

log = logging.getLogger("museum")


def run_from_hydra(cfg: DictConfig) -> list[dict] | None:
    """Validate, run the job into Hydra's output dir, print its table. Errors: see ``main``."""
    from hydra.core.hydra_config import HydraConfig

    from museum.job import format_table, run_job

    hc = HydraConfig.get()
    job_dir = Path(hc.runtime.output_dir)
    multirun = hc.mode is not None and hc.mode.name == "MULTIRUN"
    try:
        config = from_dict(OmegaConf.to_container(cfg, resolve=True))
        rows = run_job(config, job_dir, config_yaml=OmegaConf.to_yaml(cfg, resolve=True))
    except ConfigError as err:
        if not multirun:
            print(f"museum.run: {err}", file=sys.stderr)
            sys.exit(2)
        _record_failure(job_dir, f"ConfigError: {err}")
        return None
    except Exception as err:  # one failing job must not stop the rest of a sweep
        if not multirun:
            raise
        log.exception("job %s failed", job_dir)
        _record_failure(job_dir, f"{type(err).__name__}: {err}")
        return None
    print(f"\n{job_dir}\n{format_table(rows)}")
    return rows


def _record_failure(job_dir: Path, error: str) -> None:
    import json

    from museum.atomic import write_atomic

    job_dir.mkdir(parents=True, exist_ok=True)
    write_atomic(job_dir / "job.json", json.dumps({"status": "failed", "error": error}, indent=1))
    log.error("job %s failed: %s", job_dir.name, error)


@hydra.main(version_base=None, config_path="../conf", config_name="config")
def main(cfg: DictConfig) -> None:
    run_from_hydra(cfg)


if __name__ == "__main__":
    register_configs()
    main()
