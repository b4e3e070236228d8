"""Arm labels: the name of a control arm ('apf', 'all 0.95', 'selective 0.1', 'learn', 'learn (no coord)',
and an outside policy's 'policy:FACTORY', with '@' and its checkpoint's digest when it has one and
' (velocity)' for velocity actions) from an episode row, and back to its mode. The claims, the figures and the report share them."""

from __future__ import annotations

import pandas as pd

from museum.config import HEURISTIC_MODES, MODES


def arm(row) -> str:
    """Label of a control arm: 'apf', 'all 0.95', 'selective 0.1', 'learn', 'learn (no coord)'."""
    if row["mode"] in HEURISTIC_MODES:
        return f"{row['mode']} {float(row['ratio']):g}"
    if row["mode"] == "learn":
        return "learn" if bool(row["coordination"]) else "learn (no coord)"
    if row["mode"] == "policy":
        factory = str(row["policy_factory"]).rpartition(":")[2]
        digest = row.get("policy_checkpoint_sha256")
        velocity = " (velocity)" if row.get("policy_action_type") == "velocity" else ""
        return f"policy:{factory}" + (f"@{digest[:8]}" if isinstance(digest, str) else "") + velocity
    return str(row["mode"])


def arm_mode(label: str) -> str:
    """The control mode of an arm label (its first word, before a ':' too: 'selective 0.5' -> 'selective',
    'policy:ppo' -> 'policy')."""
    return label.split(" ", 1)[0].split(":", 1)[0]


ARM_COLUMNS = (
    "mode",
    "ratio",
    "coordination",
    "policy_factory",
    "policy_checkpoint_sha256",
    "policy_action_type",
)
"""the row columns an arm label is made of (a frame may lack the policy's, when it has no policy rows)"""


def arms(frame: pd.DataFrame) -> pd.Series:
    """``arm`` of every row, computed once per distinct value of ``ARM_COLUMNS``."""
    columns = [c for c in ARM_COLUMNS if c in frame.columns]
    labels: dict[tuple, str] = {}
    out = []
    for key in zip(*(frame[c] for c in columns), strict=True):
        if key not in labels:
            labels[key] = arm(dict(zip(columns, key, strict=True)))
        out.append(labels[key])
    return pd.Series(out, index=frame.index, dtype=object)


def arm_order(labels) -> list[str]:
    key = {mode: k for k, mode in enumerate(MODES)}
    return sorted(set(labels), key=lambda s: (key.get(arm_mode(s), 9), s))
