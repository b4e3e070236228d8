"""The paper's figures from the episode table. Each function returns a matplotlib Figure (or None
when its data is absent) and draws only what the table holds."""

from __future__ import annotations

import io

import numpy as np
import pandas as pd

from museum.analysis.arms import arm_order
from museum.analysis.stats import error_bars, mean_interval
from museum.config import PARAMETER_SECTIONS, action_name, section_columns

TEAMS = ("homogeneous", "heterogeneous")


def team_order(teams) -> list[str]:
    """The paper's two teams first, then any other team name the logs hold (a team is a free label)."""
    present = {str(t) for t in teams}
    return [t for t in TEAMS if t in present] + sorted(present - set(TEAMS))


def _slots(n: int) -> tuple[float, list[float]]:
    """Bar width and offsets for ``n`` bars side by side in one unit."""
    width = 0.76 / max(n, 1)
    return width, [(k - (n - 1) / 2) * width for k in range(n)]


PAGE_WIDTH = 9.0
"""inches: the widest a figure is drawn, so that at the PNG's 110 dpi it fits the report's 1000-pixel page"""


def draw_figure(draw, args: tuple) -> tuple[bytes, bytes] | None:
    """One figure as (PNG, SVG) bytes, or None when its data is absent (runs in a worker process too).
    Both are the same bytes for the same table: the SVG carries no date and fixed element ids."""
    fig = draw(*args)
    if fig is None:
        return None
    out = []
    for fmt in ("png", "svg"):
        buf = io.BytesIO()
        fig.savefig(buf, format=fmt, dpi=110, metadata={"Date": None} if fmt == "svg" else None)
        out.append(buf.getvalue())
    _plt().close(fig)
    return out[0], out[1]


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams["svg.hashsalt"] = "museum"  # element ids from this salt, not from a random one
    return plt


def fig_weight_difference(simplest: pd.DataFrame):
    """Fig. 2: learned-weight-difference levels in state (1,1), % of trials, by team, without and with
    coordination side by side; and, when both were run, their contrast: the share at each level without
    minus with coordination, with its 95% Newcombe interval, beside the claim's smallest effect."""
    from museum.analysis.claims import EQUAL_CONTRAST
    from museum.analysis.stats import share_difference_interval

    learn = simplest[(simplest["mode"] == "learn") & simplest["weight_diff_level"].notna()]
    if learn.empty:
        return None
    plt = _plt()
    both = learn["coordination"].astype(bool).nunique() == 2
    fig, axes = plt.subplots(
        1, 3 if both else 2, figsize=(PAGE_WIDTH, 3.7), squeeze=False, layout="constrained"
    )
    axes = axes[0]
    axes[1].sharey(axes[0])
    levels = np.arange(max(3, int(learn["weight_diff_level"].max()) + 1))
    teams = team_order(learn["team"])
    width, offsets = _slots(len(teams))
    if both:
        ax = axes[2]
        for k, (team, offset) in enumerate(zip(teams, offsets, strict=True)):
            t = learn[learn["team"] == team]
            free, coord = (t[t["coordination"].astype(bool) == c]["weight_diff_level"] for c in (False, True))
            stats = [share_difference_interval(free == lv, coord == lv) for lv in levels]
            ax.bar(levels + offset, [100 * g for g, _, _ in stats], width=width, color=f"C{k}",
                   yerr=100 * error_bars(stats), capsize=3)  # fmt: skip
        ax.axhline(0, color="black", linewidth=0.8)
        ax.axhline(100 * EQUAL_CONTRAST, color="grey", linestyle="--", linewidth=0.8)
        ax.annotate("smallest contrast that\ncounts (level 0)", (levels[-1] + 0.4, 100 * EQUAL_CONTRAST),
                    fontsize=7, ha="right", va="top", color="grey")  # fmt: skip
        ax.set_title("without minus with")
        ax.set_xlabel("level")
        ax.set_ylabel("points")
        ax.set_xticks(levels)
    for ax, coord in zip(axes[:2], (False, True), strict=True):
        part = learn[learn["coordination"].astype(bool) == coord]
        for team, offset in zip(teams, offsets, strict=True):
            t = part[part["team"] == team]
            if t.empty:
                continue
            freq = [100 * np.mean(t["weight_diff_level"] == lv) for lv in levels]
            ax.bar(levels + offset, freq, width=width, label=team)
        ax.set_title("with coordination" if coord else "without coordination")
        ax.set_xlabel("weight difference level in state (1,1)")
        ax.set_xticks(levels)
    axes[0].set_ylabel("% of trials")
    _legend_outside(fig, axes[:2], "outside upper center")
    return fig


def _legend_outside(fig, axes, loc: str) -> None:
    """One legend of every label the panels draw, outside the data (none when they draw nothing)."""
    handles: dict = {}
    for ax in axes:
        for h, label in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(label, h)
    if handles:
        fig.legend(list(handles.values()), list(handles), loc=loc, ncol=len(handles), fontsize=8)


def fig_waste(simplest: pd.DataFrame):
    """Fig. 3: waste time (% of episode) per control arm and team, with 95% CIs."""
    if simplest.empty:
        return None
    plt = _plt()
    arms = arm_order(simplest["arm"])
    fig, ax = plt.subplots(figsize=(9, 3.8))
    x = np.arange(len(arms))
    teams = team_order(simplest["team"])
    width, offsets = _slots(len(teams))
    for team, offset in zip(teams, offsets, strict=True):
        t = simplest[simplest["team"] == team]
        stats = [mean_interval(t[t["arm"] == a]["waste_pct"]) for a in arms]
        ax.bar(x + offset, [s[0] for s in stats], width, yerr=error_bars(stats), capsize=3, label=team)
    ax.set_xticks(x, arms, rotation=20)
    ax.set_ylabel("waste time (% of episode)")
    ax.set_ylim(0, 100)
    ax.set_title("bars: 95% bootstrap interval (none below 5 episodes)", fontsize=8)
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
        stats = [mean_interval(part[part["n_robots"] == n][metric]) for n in sizes]
        ax.errorbar(sizes, [s[0] for s in stats], yerr=error_bars(stats), marker="o", capsize=3, label=a)
    ax.set_xlabel("number of robots")
    ax.set_ylabel(ylabel)
    ax.legend()
    fig.tight_layout()
    return fig


def _curve(frame: pd.DataFrame, column_of_row) -> np.ndarray:
    """Stack one curve per episode; column_of_row(row) names the curve column to take from each row."""
    curves = []
    # records, not iterrows: the frame is wide and iterrows builds a Series per row
    for row in frame.to_dict("records"):
        value = row.get(column_of_row(row))
        if isinstance(value, list):
            curves.append(value)
    return np.array(curves, dtype=float)


def fig_learning_curves(simplest: pd.DataFrame):
    """Beyond the paper: the tracker's and the other robot's weight, and Q(1,1, .), over the episode."""
    learn = simplest[(simplest["mode"] == "learn") & (simplest["tracker"] >= 0)]
    if learn.empty or "curve_weight_r0" not in learn:
        return None
    plt = _plt()
    groups = [(t, c) for t in team_order(learn["team"]) for c in (True, False)]
    groups = [
        (t, c)
        for t, c in groups
        if not learn[(learn["team"] == t) & (learn["coordination"].astype(bool) == c)].empty
    ]
    fig, axes = plt.subplots(
        2, len(groups), figsize=(min(PAGE_WIDTH, 3.2 * len(groups)), 5.6), squeeze=False, sharex=True
    )
    for k, (team, coord) in enumerate(groups):
        part = learn[(learn["team"] == team) & (learn["coordination"].astype(bool) == coord)]
        tracker = _curve(part, lambda r: f"curve_weight_r{int(r['tracker'])}")
        other = _curve(part, lambda r: f"curve_weight_r{1 - int(r['tracker'])}")
        x = (np.arange(tracker.shape[1]) + 0.5) / tracker.shape[1] * 100
        ax = axes[0, k]
        ax.plot(x, tracker.mean(axis=0), label="final tracker")
        ax.plot(x, other.mean(axis=0), label="the other robot")
        ax.set_title(f"{team[:3]}, {'coord' if coord else 'no coord'} (n={len(part)})", fontsize=9)
        q = np.concatenate([_curve(part, lambda r, i=i: f"curve_q11_r{i}") for i in (0, 1)])
        for a in range(q.shape[2]):
            name = action_name(a)
            axes[1, k].plot(x, q[:, :, a].mean(axis=0), label=name)
        axes[1, k].set_xlabel("% of episode")
    axes[0, 0].set_ylabel("mean attraction weight")
    axes[1, 0].set_ylabel("mean Q(1,1, action)")
    axes[0, -1].legend(fontsize=8)
    axes[1, -1].legend(fontsize=8)
    fig.tight_layout()
    return fig


def fig_freeze_timing(simplest: pd.DataFrame):
    """Beyond the paper: when state (1,1) froze, for the first and the second robot to freeze it."""
    learn = simplest[
        (simplest["mode"] == "learn") & simplest["coordination"].astype(bool) & (simplest["n_robots"] == 2)
    ]
    if learn.empty or not {"freeze11_r0", "freeze11_r1"} <= set(learn):
        return None
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 3.5))
    steps = learn[["freeze11_r0", "freeze11_r1"]].to_numpy(float, copy=True)
    steps[steps < 0] = np.nan
    first = np.fmin(steps[:, 0], steps[:, 1])  # NaN only when neither robot froze
    second = np.maximum(steps[:, 0], steps[:, 1])  # NaN when either did not
    bins = np.linspace(0, float(learn["steps"].max()), 21)
    ax.hist(
        [first[~np.isnan(first)], second[~np.isnan(second)]], bins=bins, label=["first robot", "second robot"]
    )
    ax.set_xlabel("step at which state (1,1) froze")
    ax.set_ylabel("episodes")
    ax.legend()
    fig.tight_layout()
    return fig


SENSITIVITY = tuple(c for c in section_columns(PARAMETER_SECTIONS) if c not in PARAMETER_SECTIONS)
"""every model parameter, as the episode table's columns (the section names are labels, not parameters)"""


def varying_parameters(frame: pd.DataFrame) -> list[str]:
    """The model parameters that take more than one value in ``frame``."""
    return [p for p in SENSITIVITY if p in frame and frame[p].dropna().nunique() > 1]


def sensitivity_rows(simplest: pd.DataFrame, param: str) -> pd.DataFrame:
    """Rows that vary ``param`` alone: jobs tagged with it and the 'base' jobs (untagged runs: all)."""
    if "tag" in simplest and simplest["tag"].fillna("").ne("").any():
        return simplest[simplest["tag"].isin([param, "base"])]
    return simplest


def fig_sensitivity(simplest: pd.DataFrame):
    """Beyond the paper: waste and equal-weight share vs each parameter varied alone, per arm."""

    def varies_within_an_arm(param: str) -> bool:  # a parameter that only differs between arms has no curve
        data = sensitivity_rows(simplest, param)
        return bool((data.dropna(subset=[param]).groupby("arm")[param].nunique() > 1).any())

    if "tag" not in simplest or not simplest["tag"].fillna("").ne("").any():
        return None  # its experiment (experiment=sensitivity, whose jobs are tagged) did not run
    params = [p for p in varying_parameters(simplest) if varies_within_an_arm(p)]
    if not params:
        return None
    plt = _plt()
    arms = arm_order(simplest["arm"])
    color = {a: f"C{k}" for k, a in enumerate(arms)}  # one colour per arm in every panel
    cols = min(4, len(params))
    rows = -(-len(params) // cols)
    fig, axes = plt.subplots(
        2 * rows,
        cols,
        figsize=(PAGE_WIDTH, 5.2 * rows * PAGE_WIDTH / (4 * cols)),
        squeeze=False,
        layout="constrained",
    )
    for k, param in enumerate(params):
        top, bottom = axes[2 * (k // cols), k % cols], axes[2 * (k // cols) + 1, k % cols]
        data = sensitivity_rows(simplest, param)
        for a in arms:
            part = data[data["arm"] == a].dropna(subset=[param])
            values = sorted(part[param].unique())
            if len(values) < 2:
                continue
            top.plot(
                values,
                [part[part[param] == v]["waste_pct"].mean() for v in values],
                marker="o",
                color=color[a],
                label=a,
            )
            if a.startswith("learn"):
                same = [100 * (part[part[param] == v]["weight_diff_level"] == 0).mean() for v in values]
                bottom.plot(values, same, marker="o", color=color[a], label=a)
        top.set_title(param)
        top.set_ylabel("waste %")
        bottom.set_ylabel("equal weights (1,1) %")
        bottom.set_xlabel(param)
    for k in range(len(params), rows * cols):
        axes[2 * (k // cols), k % cols].set_visible(False)
        axes[2 * (k // cols) + 1, k % cols].set_visible(False)
    _legend_outside(fig, axes.flat, "outside lower center")
    return fig
