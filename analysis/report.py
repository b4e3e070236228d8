"""``python -m analysis.report DIR [DIR ...] --out OUT``: the paper's figures and claims from stored logs.

Writes episodes.csv / episodes.parquet, fig2..fig5 PNGs, report.md and a self-contained report.html.
Unreadable logs are listed under "Problems"; the exit status is non-zero only when nothing was readable.
"""

from __future__ import annotations

import sys

if __name__ == "__main__":  # run as a program: the command line, which takes stops before these imports
    from museum.analysis.report_start import cli

    cli()

import argparse
import base64
import html
import io
import json
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd

from museum.analysis.arms import arm_order, arms
from museum.analysis.claims import UNDECIDED, evaluate_claims, fmt_n
from museum.analysis.figures import (
    draw_figure,
    fig_freeze_timing,
    fig_learning_curves,
    fig_sensitivity,
    fig_vs_team_size,
    fig_waste,
    fig_weight_difference,
    varying_parameters,
)
from museum.analysis.load import drop_duplicate_episodes, load_rows
from museum.analysis.models import models_line
from museum.analysis.stage_cache import CACHE_FILE, StageCache, png_digest, read_file, rows_key
from museum.analysis.stats import (
    difference_interval,
    fmt_interval,
    mean_interval,
    paired_t_test,
    share_interval,
    welch_t_test,
)
from museum.config import ACTION_NAMES, WORLD_SECTIONS, dotted_columns, identity_diff, section_columns
from museum.files.atomic import write_atomic
from museum.files.stored import same_value, value_text
from museum.files.written import OutputSet
from museum.model.provenance import UNKNOWN_CODE

WORKER_PRELOAD = ("museum.analysis.load", "museum.analysis.figures", "matplotlib.pyplot")
"""what the report's worker processes import once, in the forkserver"""


def looks_count(text: str) -> int:
    """``--looks``: a whole number of at least 1."""
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not allowed; give the number of looks, a whole number of at least 1"
        )
    return value


def parser() -> argparse.ArgumentParser:
    """The report's command line."""
    ap = argparse.ArgumentParser(description="Build the paper's figures and report from stored episode logs.")
    ap.add_argument("dirs", nargs="+", type=Path, help="run dirs, sweep dirs or a pipeline folder")
    ap.add_argument("--out", type=Path, required=True, help="folder for the report")
    ap.add_argument("--readme", type=Path, help="also write the claims table into this file's claims block")
    ap.add_argument("--timings", action="store_true", help="print the wall time of each stage")
    ap.add_argument("--baseline", metavar="KEY=VALUE", help="the configuration the per-configuration table "
                    "compares the others with (default: the first)")  # fmt: skip
    ap.add_argument("--looks", type=looks_count, default=1, help="decide the claims as one look of a protocol "
                    "that may look this many times (pipelines.paper --powered): each interval at 1 - 0.05 / LOOKS")  # fmt: skip
    ap.add_argument("--allow-mixed-code", action="store_true", help="pool a cell's episodes even when "
                    "different code versions made them (each such cell is listed under Problems)")  # fmt: skip
    return ap


def claims(
    df: pd.DataFrame, missing: list[str] | None = None, looks: int = 1, results: list | None = None
) -> list[tuple[str, str, str, str, str]]:
    """(paper's claim, our numbers, verdict, the test behind it, episodes per cell now and needed to
    decide it) for every claim of ``analysis.claims`` whose data is present; the claims whose data is
    absent are appended to ``missing`` with what they need. ``looks``: as one look of a protocol that may
    look that many times (``analysis.claims.look_level``); ``results``: ``evaluate_claims``' already."""
    missing = [] if missing is None else missing
    out = []
    for claim, result in evaluate_claims(df, looks) if results is None else results:
        if result is None:
            missing.append(f"{claim.paper}: needs {claim.needs}")
        else:
            n = f"{result.n:,}" + (
                f"; to decide: {fmt_n(result.n_needed)}" if result.verdict == UNDECIDED else ""
            )
            out.append((claim.paper, result.ours, result.verdict, result.detail, n))
    return out


PAPER_MOTION = "random_walk"


def paper_rows(df: pd.DataFrame) -> pd.DataFrame:
    """The runs the paper's claims and figures are about: untagged runs (the paper presets, one-off runs);
    when there are none, the 'base' jobs of a sensitivity sweep. Tagged variants only feed Fig. 8."""
    motion = df["target_motion"].fillna(PAPER_MOTION) if "target_motion" in df else None
    if motion is not None:
        df = df[motion == PAPER_MOTION]  # the paper's targets random-walk; the other models have their table
    tag = df["tag"].fillna("") if "tag" in df else pd.Series("", index=df.index)
    untagged = df[tag == ""]
    return untagged if not untagged.empty else df[tag == "base"]


# what must be equal for two episodes of different arms to be a pair (same world: start and targets)
PAIR_KEYS = (*section_columns(WORLD_SECTIONS), "seed", "steps", "episode")


def first_freeze_table(learn: pd.DataFrame) -> pd.DataFrame:
    """Per team: how often the first robot to freeze (1,1) froze each action, what the other ended with,
    and how often robot 0 froze first (two-robot learning runs with coordination)."""
    names = dict(enumerate(ACTION_NAMES))
    cols = {"freeze11_r0", "freeze11_r1", "action11_r0", "action11_r1"}
    coord = (
        learn[learn["coordination"].astype(bool) & (learn["n_robots"] == 2)]
        if cols <= set(learn)
        else learn[:0]
    )
    rows = []
    for team, g in coord.groupby("team"):
        f = g[["freeze11_r0", "freeze11_r1"]].to_numpy(float, copy=True)
        f[f < 0] = np.inf
        froze = np.isfinite(f).any(axis=1)
        first = np.argmin(f, axis=1)
        acts = g[["action11_r0", "action11_r1"]].to_numpy(int)
        row = {"team": team, "episodes": len(g), "someone froze": int(froze.sum()),
               "robot 0 first %": round(100 * float(np.mean(first[froze] == 0)), 0) if froze.any() else np.nan}  # fmt: skip
        for a in range(3):
            mine = froze & (acts[np.arange(len(g)), first] == a)
            other = acts[np.arange(len(g)), 1 - first][mine]
            row[f"first froze {names[a]}"] = int(mine.sum())
            row[f"... other ends {names[a]}"] = int((other == a).sum())
        rows.append(row)
    return pd.DataFrame(rows)


def motion_table(df: pd.DataFrame) -> pd.DataFrame:
    """Beyond the paper: track and waste per target motion model and arm (untagged runs of every model),
    when the logs hold a model other than the paper's."""
    if "target_motion" not in df or set(df["target_motion"].dropna()) <= {PAPER_MOTION}:
        return pd.DataFrame()
    untagged = df[df["tag"].fillna("") == ""]
    rows = []
    keys = ["target_motion", "scenario", "team", "n_robots", "arm"]
    for (motion, scen, team, n, a), g in untagged.groupby(keys, sort=False):
        rows.append({"targets": motion, "scenario": scen, "team": team, "robots": n, "arm": a, "episodes": len(g),
                     "track %": fmt_interval(*mean_interval(g["track_pct"]), len(g)),
                     "waste %": fmt_interval(*mean_interval(g["waste_pct"]), len(g))})  # fmt: skip
    return pd.DataFrame(rows).sort_values(["scenario", "team", "robots", "targets", "arm"], kind="stable")


def tables(df: pd.DataFrame) -> list[tuple[str, pd.DataFrame]]:
    """Track %, tracker share and paired mode differences, each with a 95% CI."""
    out = []
    rows = []
    for (scen, team, n, a), g in df.groupby(["scenario", "team", "n_robots", "arm"]):
        rows.append(
            {
                "scenario": scen,
                "team": team,
                "robots": n,
                "arm": a,
                "episodes": len(g),
                "track %": fmt_interval(*mean_interval(g["track_pct"]), len(g)),
                "waste %": fmt_interval(*mean_interval(g["waste_pct"]), len(g)),
                "busy": fmt_interval(*mean_interval(g["busy_robots"]), len(g), 2),
            }
        )
    out.append(("Per arm (mean [95% bootstrap interval])", pd.DataFrame(rows)))
    # the tracker and the (1,1) weight difference are the two-robot (simplest) scenario's measures
    learn = df[(df["mode"] == "learn") & df["tracker"].notna() & (df["n_robots"] == 2)]
    if not learn.empty:
        rows = []
        for (team, a), g in learn.groupby(["team", "arm"]):
            same = float((g["weight_diff_level"] == 0).mean())
            rows.append(
                {
                    "team": team,
                    "arm": a,
                    "episodes": len(g),
                    "robot 0 tracker % [Wilson]": fmt_interval(
                        *share_interval(g["tracker"] == 0), len(g), 0, 100
                    ),
                    "equal weights %": f"{100 * same:.0f}",
                }
            )
        out.append(("Tracker share in state (1,1)", pd.DataFrame(rows)))
        first = first_freeze_table(learn)
        if not first.empty:
            out.append(("Who froze state (1,1) first, and on what (with coordination)", first))
    s = df[df["scenario"] == "simplest"]
    rows = []
    by_pair = _pairing(s)

    for team, t in s.groupby("team"):
        base = by_pair(t[t["arm"] == "learn"])
        for a in arm_order(t["arm"]):
            if a == "learn" or base.empty:
                continue
            other = by_pair(t[t["arm"] == a])
            common = base.index.intersection(other.index)
            if len(common) < 2:
                continue
            d = base[common] - other[common]
            p = paired_t_test(base[common], other[common]) if d.std() > 0 else float("nan")
            rows.append(
                {
                    "team": team,
                    "learn minus": a,
                    "pairs": len(common),
                    "waste diff (points)": fmt_interval(*mean_interval(d), len(common)),
                    "paired t-test p": f"{p:.3g}",
                }
            )
    if rows:
        out.append(("Paired waste differences, learn vs each arm, same episodes (seeds)", pd.DataFrame(rows)))
    outside = outside_policy_table(df)
    if not outside.empty:
        out.append(
            ("Outside policies against the paper's arms, paired on the same episodes (seeds)", outside)
        )
    return out


def _pairing(frame: pd.DataFrame) -> Callable[..., pd.Series]:
    """``by_pair(rows, column)``: the column of those of ``frame``'s rows, indexed by their world (equal on
    every pair key: the same scene and target motions), one value per world."""
    keys = [k for k in PAIR_KEYS if k in frame]
    # one integer per world (equal on every pair key, missing values equal too): a MultiIndex of the
    # 30-odd keys cost half a second per report
    pair = (frame.groupby(keys, dropna=False, sort=True).ngroup() if keys and not frame.empty
            else frame.index.to_series())  # fmt: skip

    def by_pair(rows: pd.DataFrame, column: str = "waste_pct") -> pd.Series:
        indexed = pd.Series(rows[column].to_numpy(), index=pair[rows.index].to_numpy())
        return indexed[~indexed.index.duplicated()]

    return by_pair


PAIRED_MEASURES = (("waste_pct", "waste (points)", 1), ("track_pct", "track (points)", 1),
                   ("busy_robots", "busy robots", 2))  # fmt: skip


def outside_policy_table(df: pd.DataFrame) -> pd.DataFrame:
    """Each outside policy's arm (mode=policy) against each of the paper's arms of its cell: the paired
    differences (policy minus arm) of waste, tracking and busy robots on the episodes both ran, each with
    its 95% interval and paired t-test."""
    from museum.analysis.arms import arm_mode
    from museum.config import OUTSIDE_MODES

    rows = []
    for (scen, team, n), cell in df.groupby(["scenario", "team", "n_robots"]):
        labels = arm_order(cell["arm"])
        policies = [a for a in labels if arm_mode(a) in OUTSIDE_MODES]
        if not policies:
            continue
        by_pair = _pairing(cell)
        for policy in policies:
            mine = cell[cell["arm"] == policy]
            for other in (a for a in labels if arm_mode(a) not in OUTSIDE_MODES):
                theirs = cell[cell["arm"] == other]
                row = {"scenario": scen, "team": team, "robots": n, "policy": policy, "minus": other}
                for column, name, digits in PAIRED_MEASURES:
                    a, b = by_pair(mine, column), by_pair(theirs, column)
                    common = a.index.intersection(b.index)
                    if len(common) < 2:
                        break
                    d = a[common] - b[common]
                    p = paired_t_test(a[common], b[common]) if d.std() > 0 else float("nan")
                    row["pairs"] = len(common)
                    row[name] = f"{fmt_interval(*mean_interval(d), len(common), digits)}, p = {p:.2g}"
                else:
                    rows.append(row)
    return pd.DataFrame(rows)


class ReportError(ValueError):
    """A report argument that does not fit the logs (e.g. a ``--baseline`` no configuration has)."""


def configuration_table(df: pd.DataFrame, baseline: str | None = None) -> pd.DataFrame:
    """One row per distinct configuration (every config field but the seed) when the logs hold several:
    the fields that differ among them as columns, by dotted name; each metric's mean and interval; and the
    waste against the ``baseline`` configuration (``KEY=VALUE``; default the first) with its interval and
    test -- paired on the episodes both ran (the same seed and index: the same scene), Welch's otherwise.
    ReportError when no configuration matches ``baseline``."""
    keyed = df[df["config_id"].notna()] if "config_id" in df else df[:0]
    ids = list(dict.fromkeys(keyed["config_id"]))
    if len(ids) < 2:
        if baseline:
            raise ReportError(f"--baseline {baseline}: the logs hold one configuration; nothing to compare.")
        return pd.DataFrame()
    idents = {c: json.loads(keyed.loc[keyed["config_id"] == c, "identity"].iloc[0] or "{}") for c in ids}
    names = sorted({k for ident in idents.values() for k in ident})
    fields = [k for k in names if len({value_text(i.get(k)) for i in idents.values()}) > 1]
    base = ids[0]
    if baseline:
        key, sep, value = baseline.partition("=")
        found = [c for c in ids if key.strip() in idents[c] and same_value(idents[c][key.strip()], value)]
        if not sep or not found:
            raise ReportError(
                f"--baseline {baseline} matches no configuration of these logs; give KEY=VALUE with KEY a "
                f"dotted config field ({', '.join(fields[:4]) or 'none differs'}) and a value the logs hold."
            )
        base = found[0]
    per_config = {c: keyed[keyed["config_id"] == c] for c in ids}
    base_waste = per_config[base].set_index(["seed", "episode"])["waste_pct"]
    rows = []
    for c in ids:
        g = per_config[c]
        row = {k: value_text(idents[c].get(k, "(absent)")) for k in fields}
        row.update({"episodes": len(g), "track %": fmt_interval(*mean_interval(g["track_pct"]), len(g)),
                    "waste %": fmt_interval(*mean_interval(g["waste_pct"]), len(g)),
                    "busy": fmt_interval(*mean_interval(g["busy_robots"]), len(g), 2)})  # fmt: skip
        if c == base:
            row.update({"waste vs baseline (points)": "baseline", "test": ""})
            rows.append(row)
            continue
        mine = g.set_index(["seed", "episode"])["waste_pct"]
        common = mine.index.intersection(base_waste.index)
        if len(common) >= 2 and len(common) == len(mine) == len(base_waste):
            d = mine[common] - base_waste[common]
            diff, how = fmt_interval(*mean_interval(d), len(common)), "paired t"
            p = paired_t_test(mine[common], base_waste[common]) if d.std() > 0 else float("nan")
        else:
            n = min(len(g), len(base_waste))
            diff, how = fmt_interval(*difference_interval(g["waste_pct"], base_waste), n), "Welch"
            p = welch_t_test(g["waste_pct"], base_waste) if n > 1 else float("nan")
        row.update({"waste vs baseline (points)": diff, "test": f"{how} p = {p:.3g}"})
        rows.append(row)
    return pd.DataFrame(rows)


def judged_line(df: pd.DataFrame, paper: pd.DataFrame) -> str:
    """Which cells the claims were judged on, and which episodes they left out and why."""
    cells = (
        paper.groupby([k for k in CELL_KEYS if k in paper], dropna=False).ngroups if not paper.empty else 0
    )
    motion = (
        df["target_motion"].fillna(PAPER_MOTION)
        if "target_motion" in df
        else pd.Series(PAPER_MOTION, index=df.index)
    )
    tagged = df["tag"].fillna("").ne("") if "tag" in df else pd.Series(False, index=df.index)
    other_motion = int((motion != PAPER_MOTION).sum())
    variants = (
        int((tagged & (motion == PAPER_MOTION)).sum())
        if not paper.empty and paper["tag"].fillna("").eq("").all()
        else 0
    )
    mixed = len(paper_rows(df)) - len(paper)
    parts = [f"{n} {why}" for n, why in ((other_motion, "of other target motion models (their own table)"),
                                        (variants, "of tagged variants (Fig. 8)"),
                                        (mixed, "in cells that mix configurations or code (see Problems)")) if n]  # fmt: skip
    return (f"The claims are judged on {len(paper)} episodes in {cells} cells (scenario, targets, team, team size, "
            f"arm); left out: {', '.join(parts) if parts else 'none'}.")  # fmt: skip


def _css(verdict: str) -> str:
    """The verdict (agrees, differs, undecided) as its CSS class."""
    return verdict.split()[0].strip(",:")


# what one arm's episodes share in the claims and figures: more than one configuration in a cell is mixing
CELL_KEYS = ("scenario", "target_motion", "team", "n_robots", "n_targets", "arm", "tag")


def split_mixed(
    frame: pd.DataFrame, keys: tuple[str, ...], allow_mixed_code: bool = False
) -> tuple[pd.DataFrame, list[str]]:
    """Drop every cell (rows equal on ``keys``) whose episodes come from more than one configuration
    (``config_id``: every config field but the seed), or from more than one code version (``code``) unless
    ``allow_mixed_code``; returns the rest and one problem line per such cell (pooled or not)."""
    if frame.empty:
        return frame, []
    keys = tuple(k for k in keys if k in frame)
    ids = frame["config_id"].fillna("unknown")
    codes = (
        frame["code"].fillna(UNKNOWN_CODE) if "code" in frame else pd.Series(UNKNOWN_CODE, index=frame.index)
    )
    problems, bad = [], pd.Series(False, index=frame.index)
    for cell, g in frame.groupby(list(keys), dropna=False):
        cell_text = ", ".join(
            f"{k}={v}" for k, v in zip(keys, cell if isinstance(cell, tuple) else (cell,), strict=True)
        )
        configs = ids[g.index]
        if configs.nunique() >= 2:
            bad[g.index] = True
            top = configs.value_counts().index[:2]
            first, second = (json.loads(g.loc[configs == c, "identity"].iloc[0] or "{}") for c in top)
            problems.append(
                f"not pooled: {cell_text} holds {len(g)} episodes of {configs.nunique()} configurations "
                f"(differing in {identity_diff(first, second)}); report each configuration from its own dirs"
            )
            continue
        versions = codes[g.index].value_counts()
        if len(versions) < 2:
            continue
        counts = ", ".join(f"{n} of code {c}" for c, n in versions.items())
        if allow_mixed_code:
            problems.append(f"pooled by --allow-mixed-code: {cell_text} holds episodes of {len(versions)} "
                            f"code versions ({counts})")  # fmt: skip
            continue
        bad[g.index] = True
        problems.append(
            f"not pooled: {cell_text} holds {len(g)} episodes of {len(versions)} code versions ({counts}); "
            "rerun the older episodes with this code (resume=false), or pass --allow-mixed-code to pool them"
        )
    return frame[~bad], problems


def paper_frame(df: pd.DataFrame, allow_mixed_code: bool = False) -> tuple[pd.DataFrame, list[str]]:
    """The episodes the paper's claims and figures are decided on: the paper's runs (``paper_rows``) less
    every cell that mixes configurations or code (``split_mixed``); and one problem line per such cell."""
    return split_mixed(paper_rows(df), CELL_KEYS, allow_mixed_code)


def claim_rows(dirs: list[Path], allow_mixed_code: bool = False) -> tuple[pd.DataFrame, list[str]]:
    """The episodes under ``dirs`` that the claims are decided on, exactly as the report decides them (each
    episode once, with its arm); and the problems (unreadable logs, duplicates, cells not pooled)."""
    df, problems = load_rows(dirs)
    df, duplicates = drop_duplicate_episodes(df)
    if df.empty:
        return df, problems + duplicates
    df["arm"] = arms(df)
    paper, mixed = paper_frame(df, allow_mixed_code)
    return paper, problems + duplicates + mixed


def md_escape(text: object) -> str:
    """Text from logs, safe in markdown: on one line (a newline in a config value would start a heading or
    a bullet), HTML entities, and markdown's own punctuation backslashed."""
    out = html.escape(" ".join(str(text).splitlines()), quote=False)
    return "".join("\\" + c if c in "\\`*[]|" else c for c in out)


def _md_table(t: pd.DataFrame) -> str:
    return t.rename(columns=md_escape).map(md_escape).to_markdown(index=False)


class Stages:
    """Wall seconds of each stage of the report, in order (``--timings``)."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = {}
        self.notes: list[str] = []
        self._last = time.perf_counter()

    def done(self, stage: str) -> None:
        now = time.perf_counter()
        self.seconds[stage] = self.seconds.get(stage, 0.0) + now - self._last
        self._last = now

    def note(self, text: str) -> None:
        self.notes.append(text)

    def line(self) -> str:
        parts = ", ".join(f"{stage} {s:.2f} s" for stage, s in self.seconds.items())
        notes = "".join(f"; {n}" for n in self.notes)
        return f"timings: {parts}; total {sum(self.seconds.values()):.2f} s{notes}"


def figure_jobs(paper: pd.DataFrame, all_simplest: pd.DataFrame) -> list[tuple[str, str, Callable, tuple]]:
    """(file name, title, drawing function, its arguments) of every figure, in the report's order."""
    simplest, extended = paper[paper["scenario"] == "simplest"], paper[paper["scenario"] == "extended"]
    large = paper[paper["scenario"] == "extended_large"]
    large = large.assign(busy_pct=100.0 * large["busy_robots"] / large["n_robots"].astype(float))
    return [
        ("fig2_weight_difference", "Fig. 2: learned weight difference in state (1,1)", fig_weight_difference,
         (simplest,)),
        ("fig3_waste", "Fig. 3: waste time per control mode", fig_waste, (simplest,)),
        ("fig4_tracked_targets", "Fig. 4: tracked targets vs team size", fig_vs_team_size,
         (extended, "tracked_targets", "tracked targets")),
        ("fig5_busy_robots", "Fig. 5: busy robots vs team size", fig_vs_team_size,
         (extended, "busy_robots", "busy robots")),
        ("fig4_large_tracked", "Beyond the paper: Fig. 4 at scale, the share of targets tracked at 12-96 robots "
         "with n / 4 targets (experiment=extended_large)", fig_vs_team_size, (large, "track_pct", "targets tracked %")),
        ("fig5_large_busy", "Beyond the paper: Fig. 5 at scale, the share of robots busy (experiment=extended_large)",
         fig_vs_team_size, (large, "busy_pct", "robots busy %")),
        ("fig6_learning_curves", "Beyond the paper: weights and Q(1,1) over the episode", fig_learning_curves,
         (simplest,)),
        ("fig7_freeze_timing", "Beyond the paper: when state (1,1) froze (with coordination)", fig_freeze_timing,
         (simplest,)),
        ("fig8_sensitivity", "Beyond the paper: sensitivity to what the paper left open (experiment=sensitivity)",
         fig_sensitivity, (all_simplest,)),
    ]  # fmt: skip


PARALLEL_FIGURES, PARALLEL_ROWS = 3, 200
"""at least this many figures to draw, and workers already started to read logs or at least this many
episodes: the figures are drawn in worker processes beside the claims (starting workers for a small
report costs more than drawing its figures here)"""


def _figure_digest(files: tuple[bytes | None, bytes | None]) -> list[str] | None:
    """The digests of a figure's PNG and SVG (None when either is absent)."""
    return None if None in files else [png_digest(f) for f in files]


def _json_default(value):
    return value.item() if isinstance(value, np.generic) else str(value)


def abstract(results: list) -> list[str]:
    """The report's opening, computed from the verdicts: how many claims reproduce, differ or are undecided;
    which reproduce; each that differs, with our numbers against the paper's and what the mechanism study
    (``analysis.claims.MECHANISMS``) found for it; each undecided one, with the episodes that would decide it.
    Markdown lines; [] when no claim has its data."""
    from museum.analysis.claims import AGREES, DIFFERS, MECHANISMS

    decided = [(c, r) for c, r in results if r is not None]
    if not decided:
        return []
    by = {v: [(c, r) for c, r in decided if r.verdict == v] for v in (AGREES, DIFFERS, UNDECIDED)}
    absent = len(results) - len(decided)
    lines = [f"Of the paper's {len(results)} claims, {len(decided)} have their data in these logs: "
             f"**{len(by[AGREES])} reproduce, {len(by[DIFFERS])} differ, {len(by[UNDECIDED])} are undecided**"
             + (f"; {absent} lack their data (see Missing)" if absent else "") + "."]  # fmt: skip
    if by[AGREES]:
        lines += ["", "Reproduced: " + "; ".join(c.paper for c, _ in by[AGREES]) + "."]
    if by[DIFFERS]:
        lines += ["", "Differ:"]
        reasons: dict[str, list[int]] = {}
        for k, (c, r) in enumerate(by[DIFFERS], 1):
            lines.append(f"- ({k}) {c.paper} (paper: {c.paper_value}). Ours: {r.headline()}.")
            reasons.setdefault(MECHANISMS.get(c.id, ""), []).append(k)
        lines += ["", "Why, per the mechanism study (docs/model.md):"]
        lines += [f"- ({', '.join(map(str, ks))}) {why}." for why, ks in reasons.items() if why]
        if "" in reasons:
            lines.append(f"- ({', '.join(map(str, reasons['']))}) not part of the mechanism study.")
    if by[UNDECIDED]:
        lines += ["", "Undecided:"]
        lines += [f"- {c.paper}: {r.ours}; {fmt_n(r.n_needed)} episodes per cell would decide it at 80% power "
                  f"(`python -m pipelines.paper --powered`)." for c, r in by[UNDECIDED]]  # fmt: skip
    return lines


def abstract_html(lines: list[str]) -> str:
    """``abstract``'s Markdown lines as HTML: paragraphs, one list per run of '- ' lines, **bold**, `code`."""
    import re

    def inline(text: str) -> str:
        text = html.escape(text)
        text = re.sub(r"\*\*(.+?)\*\*", r"<strong>\1</strong>", text)
        return re.sub(r"`(.+?)`", r"<code>\1</code>", text)

    out, items = [], []
    for line in [*lines, ""]:
        if line.startswith("- "):
            items.append(f"<li>{inline(line[2:])}</li>")
            continue
        if items:
            out.append("<ul>" + "".join(items) + "</ul>")
            items = []
        if line:
            out.append(f"<p>{inline(line)}</p>")
    return "".join(out)


def _claims_stage(
    paper: pd.DataFrame, cache: StageCache, looks: int
) -> tuple[list[tuple], list[str], str, list[str]]:
    """(verdicts, missing claims, model line, abstract), from the cache when ``paper`` and ``looks`` are
    unchanged."""
    key = rows_key("claims", paper, str(looks))
    hit, value = cache.get("claims", key, valid=lambda v: isinstance(v, dict) and "abstract" in v)
    if hit:
        return [tuple(v) for v in value["verdicts"]], value["missing"], value["model"], value["abstract"]
    missing: list[str] = []
    results = evaluate_claims(paper, looks)
    verdicts = claims(paper, missing, looks, results)
    model = models_line(paper)
    summary = abstract(results)
    cache.put("claims", key, {"verdicts": verdicts, "missing": missing, "model": model, "abstract": summary})
    return verdicts, missing, model, summary


CONFIGURATIONS = "Per configuration: the fields that differ, and the waste against the baseline"


def _tables_stage(
    paper: pd.DataFrame, unmixed: pd.DataFrame, every: pd.DataFrame, cache: StageCache, baseline: str | None
) -> list[tuple[str, pd.DataFrame]]:
    """The report's tables, from the cache when their rows are unchanged."""
    key = rows_key("tables", paper, unmixed, every, baseline or "")
    hit, value = cache.get("tables", key)
    if hit:
        return [(title, pd.DataFrame(data, columns=columns)) for title, columns, data in value]
    tabs = tables(paper)
    configurations = configuration_table(every, baseline)
    if not configurations.empty:
        tabs.insert(0, (CONFIGURATIONS, configurations))
    motions = motion_table(unmixed)
    if not motions.empty:
        tabs.append(("Beyond the paper: target motion models (untagged runs)", motions))
    stored = [
        [title, *(t.to_dict(orient="split", index=False)[k] for k in ("columns", "data"))]
        for title, t in tabs
    ]
    cache.put("tables", key, json.loads(json.dumps(stored, default=_json_default)))
    return tabs


def build_report(
    dirs: list[Path],
    out: Path,
    stages: Stages | None = None,
    allow_mixed_code: bool = False,
    baseline: str | None = None,
    looks: int = 1,
) -> int:
    """Write every output into ``out``; returns the number of episodes used (0: nothing readable).
    ``stages`` receives the wall time of each stage; ``allow_mixed_code`` pools the episodes of a cell that
    other code versions made (each such cell is still listed under Problems)."""
    from museum.jobs.pools import LazyPool, cpu_count

    # the forkserver imports what reading and drawing need once, while this process imports what the
    # claims need (``_prepare_claims``): on 2 cores the two overlap
    with LazyPool(cpu_count(), preload=WORKER_PRELOAD) as pool:
        return _build_report(dirs, out, stages or Stages(), pool, allow_mixed_code, baseline, looks)


def prepare(dirs: list[Path]) -> None:
    """Do now what a report over ``dirs`` can do before its last logs exist: import and compose what the
    claims need, read the rows of the logs there already are into their cache (on this core), and start
    the workers' forkserver. ``pipelines.paper`` calls it while its second sweep runs."""
    from museum.jobs.pools import start_server

    _prepare_claims()
    load_rows(dirs, workers=1)
    start_server(WORKER_PRELOAD)


def _prepare_claims() -> None:
    """Import and compose what the claims stage needs (scipy's distribution functions, the model presets),
    ahead of it."""
    import scipy.special  # noqa: F401

    from museum.analysis.models import presets

    presets()


def _build_report(
    dirs: list[Path],
    out: Path,
    stages: Stages,
    pool,
    allow_mixed_code: bool,
    baseline: str | None,
    looks: int,
) -> int:
    notes: list[str] = []
    df, problems = load_rows(dirs, pool=pool, while_starting=_prepare_claims, notes=notes)
    stages.done("read logs")
    for note in notes:
        print(f"analysis.report: {note}", file=sys.stderr)
    for p in problems:
        print(f"analysis.report: skipped {p}", file=sys.stderr)
    df, duplicates = drop_duplicate_episodes(df)
    for p in duplicates:
        print(f"analysis.report: {p}", file=sys.stderr)
    problems += duplicates
    if df.empty:
        return 0
    outputs = OutputSet(out)  # every file of the report, renamed into place together at the end
    cache = StageCache(out)
    df["arm"] = arms(df)
    table = df[
        [c for c in df.columns if not c.startswith("curve_") and c not in ("identity", "row_digest")]
    ]  # lists: figures only; the digest: the cache only
    table = table.rename(columns=dotted_columns(table.columns))  # config fields by their dotted names
    outputs.put("episodes.csv", table.to_csv(index=False))
    buf = io.BytesIO()
    table.to_parquet(buf, index=False)
    outputs.put("episodes.parquet", buf.getvalue())
    stages.done("episode table")
    if baseline:
        configuration_table(df, baseline)  # a --baseline no configuration has: refused before any output
    paper, mixed = paper_frame(df, allow_mixed_code)
    all_simplest, mixed_variants = split_mixed(
        df[df["scenario"] == "simplest"], CELL_KEYS + tuple(varying_parameters(df)), allow_mixed_code
    )
    problems += mixed + [p for p in mixed_variants if p not in mixed]
    stages.done("cells")
    figures = figure_jobs(paper, all_simplest)
    images: dict[str, tuple[bytes, bytes] | None] = {}
    todo = []
    for name, _title, draw, args in figures:
        key = rows_key(name, *args)
        data = (read_file(out / f"{name}.png"), read_file(out / f"{name}.svg"))
        # a drawn figure is reused while its PNG and SVG in ``out`` are the ones this cache entry wrote
        hit, digest = cache.get(name, key, valid=lambda d, data=data: d is None or _figure_digest(data) == d)
        if hit:
            images[name] = None if digest is None else data
        else:
            todo.append((name, key, draw, args))
    parallel = (
        pool.workers > 1 and len(todo) >= PARALLEL_FIGURES and (pool.started or len(df) >= PARALLEL_ROWS)
    )
    # the heaviest figure first, so that the last one to finish is a light one
    todo.sort(key=lambda job: job[0] != "fig6_learning_curves")
    drawing = (
        {name: pool.get().submit(draw_figure, draw, args) for name, _, draw, args in todo} if parallel else {}
    )
    verdicts, missing_claims, model, summary = _claims_stage(paper, cache, looks)
    outputs.put("claims.md", claims_table(verdicts, len(paper), model, looks))
    stages.done("claims")
    unmixed = split_mixed(df, CELL_KEYS, allow_mixed_code)[0]  # the mixed cells' problems: above
    tabs = _tables_stage(paper, unmixed, df, cache, baseline)
    stages.done("tables")
    for name, key, draw, args in todo:
        images[name] = drawing[name].result() if parallel else draw_figure(draw, args)
        cache.put(name, key, None if images[name] is None else _figure_digest(images[name]))
    images = {name: images[name] for name, *_ in figures if images[name] is not None}  # the report's order
    for name, (png, svg) in images.items():
        outputs.put(f"{name}.png", png)
        outputs.put(f"{name}.svg", svg)  # for papers: the same figure as vectors
    stages.done("figures")
    titles = {name: title for name, title, *_ in figures}
    missing = [
        f"{title}: no data for it in these logs" for name, title in titles.items() if name not in images
    ]
    missing += missing_claims
    jobs = df["job"].nunique()
    m = md_escape
    judged = judged_line(df, paper)
    md = ["# museum report", ""] + (["## Abstract", "", *summary, ""] if summary else [])
    md += [f"{len(df)} episodes from {jobs} jobs.", "", "## Claims", ""]
    level = f"Each verdict is {interval_words(looks)} against the claim's smallest effect of interest."
    if verdicts:
        md += [m(model), "", m(judged), "", level, ""]
        md += ["| paper | ours | verdict | test | episodes per cell |", "|---|---|---|---|---|"]
        md += [f"| {m(c)} | {m(n)} | {m(v)} | {m(d)} | {m(k)} |" for c, n, v, d, k in verdicts]
    else:
        md += ["No claim of the paper has its data in these logs (see Missing)."]
    for name in images:
        md += ["", f"## {titles[name]}", "", f"![{titles[name]}]({name}.png)", "", f"[SVG]({name}.svg)"]
    for title, t in tabs:
        md += ["", f"## {title}", "", _md_table(t)]
    if missing:
        md += ["", "## Missing", ""] + [f"- {m(x)}" for x in missing]
    md += ["", "## Problems", ""] + ([f"- {m(p)}" for p in problems] or ["none"])
    outputs.put("report.md", "\n".join(md))
    e = html.escape
    h = [
        "<!doctype html><html><head><meta charset='utf-8'><title>museum report</title>",
        "<style>body{font-family:sans-serif;max-width:1000px;margin:auto}img{max-width:100%}table{border-collapse:collapse}"
        "td,th{border:1px solid #ccc;padding:3px 6px}.differs{color:#b00}.agrees{color:#070}.undecided{color:#a60}</style></head><body>",
        "<h1>museum report</h1>",
        *(["<h2>Abstract</h2>", abstract_html(summary)] if summary else []),
        f"<p>{len(df)} episodes from {jobs} jobs.</p>",
        "<h2>Claims</h2>",
    ]
    if verdicts:
        h.append(f"<p>{e(model)}</p><p>{e(judged)}</p><p>{e(level)}</p>")
        h.append(
            "<table><tr><th>paper</th><th>ours</th><th>verdict</th><th>test</th><th>episodes per cell</th></tr>"
        )
        h += [
            f"<tr><td>{e(c)}</td><td>{e(n)}</td><td class='{e(_css(v))}'>{e(v)}</td><td>{e(d)}</td><td>{e(k)}</td></tr>"
            for c, n, v, d, k in verdicts
        ]
        h.append("</table>")
    else:
        h.append("<p>No claim of the paper has its data in these logs (see Missing).</p>")
    for name, (png, _svg) in images.items():
        data = base64.b64encode(png).decode()
        title = titles[name]
        h.append(f"<h2>{e(title)}</h2><img alt='{e(title)}' src='data:image/png;base64,{data}'>"
                 f"<p><a href='{e(name)}.svg'>SVG</a></p>")  # fmt: skip
    for title, t in tabs:
        h.append(f"<h2>{e(title)}</h2>" + t.to_html(index=False, escape=True))
    if missing:
        h.append("<h2>Missing</h2><ul>" + "".join(f"<li>{e(x)}</li>" for x in missing) + "</ul>")
    h.append(
        "<h2>Problems</h2><ul>" + ("".join(f"<li>{e(p)}</li>" for p in problems) or "<li>none</li>") + "</ul>"
    )
    h.append("</body></html>")
    outputs.put("report.html", "\n".join(h))
    outputs.put(CACHE_FILE, cache.content())
    outputs.commit()
    if cache.failed:
        print(f"analysis.report: the report cache in {out} failed its check for {', '.join(cache.failed)}; "
              "made them again", file=sys.stderr)  # fmt: skip
    stages.done("report files")
    stages.note(f"{len(todo)} of {len(figures)} figures drawn" + (f" in {pool.workers} workers" if parallel else "")
                + (f"; from the cache: {', '.join(cache.hits)}" if cache.hits else ""))  # fmt: skip
    return len(df)


README_START, README_END = "<!-- claims:start -->", "<!-- claims:end -->"
"""the README's generated claims table lies between these two lines (``--readme``)"""


def interval_words(looks: int) -> str:
    """What the verdicts' intervals are: '95%', or the corrected level of a protocol's looks."""
    if looks == 1:
        return "a decision on a 95% interval"
    from museum.analysis.claims import look_level

    return (f"a decision on a {100 * look_level(looks):.2f}% interval: one of the {looks} looks the powered "
            "protocol may take, together at 95% (Bonferroni)")  # fmt: skip


def claims_table(
    verdicts: list[tuple[str, str, str, str, str]], episodes: int, model: str = "", looks: int = 1
) -> str:
    """The claims as a Markdown table: claim, verdict, our numbers, episodes per cell, the test; after the
    model the verdicts come from (``analysis.models.models_line``)."""
    m = md_escape
    lines = [f"{episodes} episodes of the paper's runs; each verdict is {interval_words(looks)} against the "
             f"claim's smallest effect of interest (analysis/claims.py, docs/spec.md). {m(model)}".rstrip(), "", "| claim | verdict | ours | episodes per cell | test |",
             "|---|---|---|---|---|"]  # fmt: skip
    lines += [f"| {m(c)} | {m(v)} | {m(n)} | {m(k)} | {m(d)} |" for c, n, v, d, k in verdicts]
    return "\n".join(lines) + "\n"


def update_readme(readme: Path, table: str) -> None:
    """Replace the README's block between README_START and README_END with ``table``."""
    text = readme.read_text()
    if README_START not in text or README_END not in text:
        raise ValueError(f"{readme} has no {README_START} ... {README_END} block to replace")
    head, rest = text.split(README_START, 1)
    tail = rest.split(README_END, 1)[1]
    write_atomic(readme, f"{head}{README_START}\n{table}{README_END}{tail}".encode())


def main(argv: list[str] | None = None) -> int:
    """The report's command line; Ctrl-C or SIGTERM ends it within a second, its workers with it, the
    folder's earlier report untouched (exit 130)."""
    from museum.files.procs import stop_on_sigterm

    stop_on_sigterm()
    try:
        return _main(argv)
    except KeyboardInterrupt:
        print("analysis.report: stopped; the report folder holds what it held before (a report's files are "
              "replaced only together, at its end).", file=sys.stderr)  # fmt: skip
        return 130


def _main(argv: list[str] | None) -> int:
    args = parser().parse_args(argv)
    for d in args.dirs:
        if not d.exists():
            print(
                f"analysis.report: {d} does not exist; give run, sweep or pipeline dirs holding episode logs.",
                file=sys.stderr,
            )
            return 2
    if args.out.exists() and not args.out.is_dir():
        print(
            f"analysis.report: --out {args.out} exists and is not a directory; give a folder.",
            file=sys.stderr,
        )
        return 2
    inputs = {d.resolve() for d in args.dirs}
    if args.out.resolve() in inputs:
        print(f"analysis.report: --out {args.out} is one of the report's inputs; give a folder of its own "
              "for the report (e.g. --out <dir>/report).", file=sys.stderr)  # fmt: skip
        return 2
    from museum.files.folder_lock import FolderBusy, FolderLock

    stages = Stages()
    try:
        with FolderLock(args.out, "analysis.report"):
            n = build_report(args.dirs, args.out, stages, args.allow_mixed_code, args.baseline, args.looks)
    except FolderBusy as err:
        print(f"analysis.report: {err}", file=sys.stderr)
        return 1
    except ReportError as err:  # nothing was written: the report's files are replaced only at its end
        print(f"analysis.report: {err}", file=sys.stderr)
        return 2
    except OSError as err:
        from museum.files.atomic import os_error_text

        print(f"analysis.report: {os_error_text(err)}; give a writable --out folder; the report there "
              "before, if any, is left as it was.", file=sys.stderr)  # fmt: skip
        return 1
    if n == 0:
        print(
            f"analysis.report: no readable episode log under {', '.join(map(str, args.dirs))}; "
            "run `python -m museum.run` with record=mcap first.",
            file=sys.stderr,
        )
        return 1
    print(f"report of {n} episodes: {args.out / 'report.html'}")
    if args.timings:
        print(stages.line())
    if args.readme:
        try:
            update_readme(args.readme, (args.out / "claims.md").read_text())
        except (OSError, ValueError) as err:
            print(f"analysis.report: --readme {args.readme}: {err}", file=sys.stderr)
            return 2
        print(f"claims table written into {args.readme}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
