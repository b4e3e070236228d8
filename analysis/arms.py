"""Arm labels: the name of a control arm of the paper ('apf', 'all 0.95', 'selective 0.1', 'learn',
'learn (no coord)') from an episode row, and back to its mode. The claims, the figures and the report
share them."""

from __future__ import annotations

import pandas as pd

from museum.config import HEURISTIC_MODES, MODES


def arm(row) -> str:
    """Label of a control arm: 'apf', 'all 0.95', 'selective 0.1', 'learn', 'learn (no coord)'."""
    if row["mode"] in HEURISTIC_MODES:
        return f"{row['mode']} {float(row['ratio']):g}"
    if row["mode"] == "learn":
        return "learn" if bool(row["coordination"]) else "learn (no coord)"
    return str(row["mode"])


def arm_mode(label: str) -> str:
    """The control mode of an arm label (``arm``'s first word: 'selective 0.5' -> 'selective')."""
    return label.split(" ", 1)[0]


def arms(frame: pd.DataFrame) -> pd.Series:
    """``arm`` of every row, computed once per distinct (mode, ratio, coordination)."""
    labels: dict[tuple, str] = {}
    out = []
    for key in zip(frame["mode"], frame["ratio"], frame["coordination"], strict=True):
        if key not in labels:
            labels[key] = arm(dict(zip(("mode", "ratio", "coordination"), key, strict=True)))
        out.append(labels[key])
    return pd.Series(out, index=frame.index, dtype=object)


def arm_order(labels) -> list[str]:
    key = {mode: k for k, mode in enumerate(MODES)}
    return sorted(set(labels), key=lambda s: (key.get(arm_mode(s), 9), s))
