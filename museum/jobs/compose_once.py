"""Each job of a local sweep composed once, not twice.

Hydra's sweeper composes every job of a batch to check it can (``Sweeper.validate_batch_is_legal``), throws
the configs away, and the basic launcher then composes each job again before running it
(``ConfigLoaderImpl.load_sweep_config``). One composition of a paper job takes about 0.2 s here, on the
core the episodes' workers also need. While ``keep_checked_configs`` is in effect, the check's configs are
kept (at most ``KEPT_AT_MOST``) and each is handed to the launch of its job instead of composing it again:
the same function of the same master config and overrides, composed a few seconds earlier.

Only for the basic launcher (``museum.jobs.callbacks.SweepReport`` installs it): the other launchers compose in
processes of their own, where a kept config would never be used.
"""

from __future__ import annotations

import collections
from typing import Any

KEPT_AT_MOST = 256
"""configs kept between the check and the launch (about 0.16 MB each); the jobs beyond compose again"""

_kept: dict[tuple[int, tuple[str, ...]], collections.deque] = {}
"""(id of the master config, the job's overrides) -> the configs composed for it by the check, oldest first"""
_checking = False
"""True while the sweeper checks a batch: the configs composed then are kept"""
_originals: dict[str, Any] = {}
"""Hydra's two methods while they are replaced (empty otherwise)"""


def _load_sweep_config(self: Any, master_config: Any, sweep_overrides: list[str]) -> Any:
    key = (id(master_config), tuple(sweep_overrides))
    if not _checking and _kept.get(key):
        config = _kept[key].popleft()
        if not _kept[key]:
            del _kept[key]
        return config
    config = _originals["load_sweep_config"](self, master_config, sweep_overrides)
    if _checking and sum(len(q) for q in _kept.values()) < KEPT_AT_MOST:
        _kept.setdefault(key, collections.deque()).append(config)
    return config


def _validate_batch_is_legal(self: Any, batch: Any) -> None:
    global _checking
    _checking = True
    try:
        _originals["validate_batch_is_legal"](self, batch)
    finally:
        _checking = False


def keep_checked_configs() -> None:
    """From now on, a sweep's launch takes each job's config from the sweeper's check (idempotent)."""
    from hydra._internal.config_loader_impl import ConfigLoaderImpl
    from hydra.plugins.sweeper import Sweeper

    if _originals:
        return
    _originals["load_sweep_config"] = ConfigLoaderImpl.load_sweep_config
    _originals["validate_batch_is_legal"] = Sweeper.validate_batch_is_legal
    ConfigLoaderImpl.load_sweep_config = _load_sweep_config
    Sweeper.validate_batch_is_legal = _validate_batch_is_legal


def in_effect() -> bool:
    """Whether ``keep_checked_configs`` is in effect."""
    return bool(_originals)


def compose_every_time() -> None:
    """Undo ``keep_checked_configs`` and drop what it kept."""
    from hydra._internal.config_loader_impl import ConfigLoaderImpl
    from hydra.plugins.sweeper import Sweeper

    if _originals:
        ConfigLoaderImpl.load_sweep_config = _originals.pop("load_sweep_config")
        Sweeper.validate_batch_is_legal = _originals.pop("validate_batch_is_legal")
    _kept.clear()
