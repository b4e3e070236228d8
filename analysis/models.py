"""Which model an episode ran: the ``conf/model`` preset its model fields match, or the nearest preset and
what differs from it. The report names the model of each claim's cells with it."""

from __future__ import annotations

import functools
import math
from typing import Any

import pandas as pd

MODEL_SECTIONS = ("behaviour", "learn")
"""the sections whose every field is part of the model (beside the fields a preset file sets)"""


def _preset_names() -> list[str]:
    from museum.config import CONF_DIR

    return sorted(p.stem for p in (CONF_DIR / "model").glob("*.yaml"))


@functools.cache
def presets() -> dict[str, dict[str, Any]]:
    """Every ``conf/model`` preset's model columns (episode-table names and values), calibrated first."""
    import yaml

    from museum.config import CONF_DIR, column_name, compose, config_columns, identity, section_columns

    names = sorted(_preset_names(), key=lambda n: (n != "calibrated", n))
    columns = list(section_columns(MODEL_SECTIONS))
    for name in names:  # and every field a preset file sets outside those sections
        text = yaml.safe_load((CONF_DIR / "model" / f"{name}.yaml").read_text()) or {}
        set_here = [column_name(f"{s}.{f}") for s, fields in text.items() for f in (fields or {})]
        columns += sorted(c for c in set_here if c not in columns)
    out = {}
    for name in names:
        values = config_columns(identity(compose([f"model={name}", "mode=learn"])))
        out[name] = {c: values[c] for c in columns}
    return out


def _missing(v: Any) -> bool:
    return v is None or (isinstance(v, float) and math.isnan(v))


def _same(row_value: Any, preset_value: Any, default: Any) -> bool:
    """Equal, or absent from the row where the preset has the field's default (a log written before the
    field existed ran the model without it)."""
    if _missing(row_value):
        return _missing(preset_value) or preset_value == default
    if _missing(preset_value):
        return False
    if isinstance(row_value, int | float) and isinstance(preset_value, int | float):
        return float(row_value) == float(preset_value)
    return row_value == preset_value


def label(values: dict[str, Any]) -> str:
    """'calibrated', or 'calibrated with max_accel=0.4, max_turn_rate=3.14159' (the nearest preset)."""
    all_presets = presets()
    default = all_presets["calibrated"]
    best, best_diff = "", None
    for name, preset in all_presets.items():
        diff = [c for c, v in preset.items() if not _same(values.get(c), v, default[c])]
        if best_diff is None or len(diff) < len(best_diff):
            best, best_diff = name, diff
    if not best_diff:
        return best
    return f"{best} with " + ", ".join(f"{c}={values.get(c)}" for c in best_diff)


def model_labels(df: pd.DataFrame) -> pd.Series:
    """The model of every episode (row) of an episode table."""
    columns = list(next(iter(presets().values())))
    present = [c for c in columns if c in df]
    if df.empty:
        return pd.Series([], dtype=object, index=df.index)
    keys = df[present].astype(object).where(df[present].notna(), None)
    cache: dict[tuple, str] = {}
    out = []
    for values in keys.itertuples(index=False, name=None):
        if values not in cache:
            cache[values] = label(dict(zip(present, values, strict=True)))
        out.append(cache[values])
    return pd.Series(out, index=df.index)


def models_line(df: pd.DataFrame, cell_keys: tuple[str, ...] = ("scenario", "team", "arm")) -> str:
    """One line for the report: 'Model: calibrated.', or each model with the cells it ran."""
    if df.empty:
        return ""
    labels = model_labels(df)
    if labels.nunique() == 1:
        return f"Model: {labels.iloc[0]}."
    parts = []
    for name, g in df.groupby(labels):
        cells = sorted({" ".join(str(v) for v in c) for c in g[list(cell_keys)].itertuples(index=False)})
        parts.append(f"{name} for {', '.join(cells)}")
    return "Models: " + "; ".join(parts) + "."
