"""The paper's figures from the episode table. Each function returns a matplotlib Figure (or None
when its data is absent) and draws only what the table holds."""

from __future__ import annotations

import numpy as np
import pandas as pd

TEAMS = ("homogeneous", "heterogeneous")


def arm(row) -> str:
    """Label of a control arm: 'apf', 'all 0.95', 'selective 0.1', 'learn', 'learn (no coord)'."""
    if row["mode"] in ("all", "selective"):
        return f"{row['mode']} {float(row['ratio']):g}"
    if row["mode"] == "learn":
        return "learn" if bool(row["coordination"]) else "learn (no coord)"
    return str(row["mode"])


def arm_order(labels) -> list[str]:
    key = {"apf": 0, "all": 1, "selective": 2, "learn": 3}
    return sorted(set(labels), key=lambda s: (key.get(s.split()[0], 9), s))


def mean_ci(values) -> tuple[float, float]:
    """Mean and half-width of its 95% confidence interval (Student t)."""
    from scipy import stats

    v = np.asarray(values, dtype=float)
    if v.size < 2:
        return float(v.mean()) if v.size else float("nan"), float("nan")
    return float(v.mean()), float(stats.t.ppf(0.975, v.size - 1) * v.std(ddof=1) / np.sqrt(v.size))


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def fig_weight_difference(simplest: pd.DataFrame):
    """Fig. 2: learned-weight-difference levels in state (1,1), % of trials, by team and coordination."""
    learn = simplest[(simplest["mode"] == "learn") & simplest["weight_diff_level"].notna()]
    if learn.empty:
        return None
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.5), sharey=True)
    levels = np.arange(max(3, int(learn["weight_diff_level"].max()) + 1))
    for ax, coord in zip(axes, (False, True), strict=True):
        part = learn[learn["coordination"].astype(bool) == coord]
        for k, team in enumerate(TEAMS):
            t = part[part["team"] == team]
            if t.empty:
                continue
            freq = [100 * np.mean(t["weight_diff_level"] == lv) for lv in levels]
            ax.bar(levels + (k - 0.5) * 0.38, freq, width=0.38, label=team)
        ax.set_title("with coordination" if coord else "without coordination")
        ax.set_xlabel("weight difference level in state (1,1)")
        ax.set_xticks(levels)
    axes[0].set_ylabel("% of trials")
    axes[1].legend()
    fig.tight_layout()
    return fig


def fig_waste(simplest: pd.DataFrame):
    """Fig. 3: waste time (% of episode) per control arm and team, with 95% CIs."""
    if simplest.empty:
        return None
    plt = _plt()
    arms = arm_order(simplest["arm"])
    fig, ax = plt.subplots(figsize=(9, 3.8))
    x = np.arange(len(arms))
    for k, team in enumerate(TEAMS):
        t = simplest[simplest["team"] == team]
        if t.empty:
            continue
        stats = [mean_ci(t[t["arm"] == a]["waste_pct"]) for a in arms]
        ax.bar(
            x + (k - 0.5) * 0.38,
            [s[0] for s in stats],
            0.38,
            yerr=[s[1] for s in stats],
            capsize=3,
            label=team,
        )
    ax.set_xticks(x, arms, rotation=20)
    ax.set_ylabel("waste time (% of episode)")
    ax.legend()
    fig.tight_layout()
    return fig


def fig_vs_team_size(extended: pd.DataFrame, metric: str, ylabel: str):
    """Fig. 4 (tracked_targets) and Fig. 5 (busy_robots): mean vs team size per arm, 95% CIs."""
    if extended.empty:
        return None
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 3.8))
    for a in arm_order(extended["arm"]):
        part = extended[extended["arm"] == a]
        sizes = sorted(part["n_robots"].unique())
        stats = [mean_ci(part[part["n_robots"] == n][metric]) for n in sizes]
        ax.errorbar(sizes, [s[0] for s in stats], yerr=[s[1] for s in stats], marker="o", capsize=3, label=a)
    ax.set_xlabel("number of robots")
    ax.set_ylabel(ylabel)
    ax.legend()
    fig.tight_layout()
    return fig
