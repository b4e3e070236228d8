"""``python -m pipelines.mechanisms [--out DIR] [--rows NAME ...] [--learn-episodes N] [--list]``: the
mechanism study of docs/model.md.

Each row is one mechanism at its pre-stated values, or one point of its one-at-a-time grid (``ROWS``,
written before any run). For each row: the paper's two sweeps with the row's overrides (every arm,
30 episodes, into DIR/ROW/simplest and DIR/ROW/extended), then the four learning jobs of the simplest
scenario (both teams, with and without coordination) raised to ``--learn-episodes`` (800); then every
claim of ``analysis.claims`` from the row's stored logs. The table of all rows run so far goes to
DIR/mechanisms.md; each row's claims to DIR/ROW/claims.md. Rerunning resumes (finished episodes are kept).
The full report of a row (figures too): ``python -m analysis.report DIR/ROW/simplest DIR/ROW/extended
--out DIR/ROW/report``.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

PI = math.pi
ROWS: dict[str, tuple[str, list[str]]] = {
    "baseline": ("the calibrated model, no mechanism", []),
    "M1": ("inertia, pre-stated", ["behaviour.max_accel=0.4", f"behaviour.max_turn_rate={PI!r}"]),
    **{f"M1_accel{a:g}": (f"inertia, max_accel {a:g}", [f"behaviour.max_accel={a}", f"behaviour.max_turn_rate={PI!r}"])
       for a in (0.1, 0.2, 0.8, 1.6)},
    **{f"M1_turn_{name}": (f"inertia, max_turn_rate {label}", ["behaviour.max_accel=0.4", f"behaviour.max_turn_rate={v!r}"])
       for name, label, v in (("pi4", "pi/4", PI / 4), ("pi2", "pi/2", PI / 2), ("2pi", "2 pi", 2 * PI))},
    "M2": ("body contact, pre-stated (exponent 1)", ["behaviour.contact_push=true", "behaviour.contact_exponent=1.0"]),
    **{f"M2_exp{k:g}": (f"body contact, exponent {k:g}", ["behaviour.contact_push=true", f"behaviour.contact_exponent={k}"])
       for k in (0.5, 2.0)},
    "M3": ("first arrival, pre-stated (no contest)", ["learn.tracking_credit=first", "learn.contest_delay=-1"]),
    **{f"M3_delay{d}": (f"first arrival, contest delay {d}", ["learn.tracking_credit=first", f"learn.contest_delay={d}"])
       for d in (10, 50, 100)},
    "M4": ("decision timing, pre-stated (k = 1)", ["learn.reselect_speed_exponent=1.0"]),
    **{f"M4_k{k:g}": (f"decision timing, k = {k:g}", [f"learn.reselect_speed_exponent={k}"]) for k in (0.5, 2.0)},
}  # fmt: skip
"""row name -> (what it is, its overrides); the grid docs/model.md pre-registered"""
LEARN_EPISODES = 800
OPEN_CLAIMS = ("fig2_weight_gap", "tracker_heterogeneous")
"""the claims the study is about, beside the coordination contrast (the two Fig. 2 equal-weight claims)"""


def run_row(out: Path, row: str, learn_episodes: int, extra: list[str]) -> int:
    """The paper's sweeps with the row's overrides (then ``extra``), then its learning jobs raised. Returns
    the exit status."""
    from museum.pipelines.paper import PRESETS, _run, extend_job, job_overrides, sweep_command

    overrides = [*ROWS[row][1], *extra]
    for preset in PRESETS:
        status = _run(sweep_command(preset, out, overrides))
        if status != 0:
            return status
    for job in sorted(p for p in (out / "simplest").iterdir() if (p / ".hydra").is_dir()):
        if any(o in ("mode=learn", "mode=learn_nc") for o in job_overrides(job)):
            status = extend_job(job, learn_episodes)
            if status != 0:
                return status
    return 0


def paper_table(folder: Path):
    """A row's episodes as the report decides its claims on them (``analysis.report.claim_rows``)."""
    from museum.analysis.report import claim_rows

    df, problems = claim_rows([folder / "simplest", folder / "extended"])
    if problems:
        print(f"[mechanisms] {folder}: {len(problems)} problems, e.g. {problems[0]}", file=sys.stderr)
    return df


def contrast(df) -> str:
    """Coordination's contrast on Fig. 2: equal-weight shares with and without it, and their difference."""
    from museum.analysis.claims import equal_weight_flags
    from museum.analysis.stats import difference_interval

    c, nc = equal_weight_flags(df, True), equal_weight_flags(df, False)
    gap, lo, hi = difference_interval(nc.astype(float), c.astype(float))
    return (f"{100 * c.mean():.1f}% vs {100 * nc.mean():.1f}%: nc - c {100 * gap:+.1f} "
            f"[{100 * lo:+.1f}, {100 * hi:+.1f}] points")  # fmt: skip


HEADER = (
    "| row | what | weight gap hom - het | faster robot the tracker (het) | equal weights c vs nc | "
    "the other claims that agree | verdicts changed from baseline |\n|---|---|---|---|---|---|---|\n"
)


def table_row(row: str, folder: Path, base: dict | None) -> tuple[str, dict]:
    """One row of the study's table (and its verdicts); writes the row's claims.md."""
    from museum.analysis.claims import AGREES, evaluate_claims
    from museum.analysis.models import models_line
    from museum.analysis.report import claims, claims_table
    from museum.files.atomic import write_atomic

    df = paper_table(folder)
    results = {claim.id: result for claim, result in evaluate_claims(df)}
    verdicts = {cid: (r.verdict if r else "no data") for cid, r in results.items()}
    others = [cid for cid in verdicts if cid not in OPEN_CLAIMS]
    agreeing = sum(verdicts[cid] == AGREES for cid in others)
    changed = [f"{cid}: {base[cid]} -> {v}" for cid, v in verdicts.items() if base and v != base[cid]]

    def cell(cid: str) -> str:
        r = results[cid]
        return f"{r.ours}: **{r.verdict}**" if r else "no data"

    write_atomic(
        folder / "claims.md",
        claims_table(claims(df), int(df.groupby("job").size().min()), models_line(df)).encode(),
    )
    line = (f"| {row} | {ROWS[row][0]} | {cell('fig2_weight_gap')} | {cell('tracker_heterogeneous')} | "
            f"{contrast(df)} | {agreeing} of {len(others)} | {'; '.join(changed) or '-'} |\n")  # fmt: skip
    return line, verdicts


def write_table(out: Path) -> Path:
    """DIR/mechanisms.md: every row that has logs, in ROWS order, against the baseline's verdicts."""
    from museum.files.atomic import write_atomic

    text, base = HEADER, None
    for row in ROWS:
        folder = out / row
        if (folder / "simplest").is_dir():
            line, verdicts = table_row(row, folder, base)
            base = verdicts if row == "baseline" else base
            text += line
    path = out / "mechanisms.md"
    write_atomic(path, text.encode())
    return path


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Run docs/model.md's mechanism study and tabulate its claims.")
    ap.add_argument("--out", type=Path, default=Path("outputs/mechanisms"), help="folder for every row")
    ap.add_argument("--rows", nargs="*", default=list(ROWS), help="rows to run (default: all), see --list")
    ap.add_argument("--learn-episodes", type=int, default=LEARN_EPISODES,
                    help="episodes of each learning job of the simplest scenario")  # fmt: skip
    ap.add_argument("--list", action="store_true", help="print the rows and their overrides, run nothing")
    ap.add_argument("--table-only", action="store_true", help="only tabulate the rows already run")
    ap.add_argument("overrides", nargs="*", help="Hydra overrides for every row, after the row's own "
                    "(e.g. episodes=10 steps=5000 for a quick look)")  # fmt: skip
    args = ap.parse_args(argv)
    unknown = [r for r in args.rows if r not in ROWS]
    if unknown:
        hint = " (Hydra overrides go before --rows)" if any("=" in r for r in unknown) else ""
        print(f"pipelines.mechanisms: no row {', '.join(map(repr, unknown))}{hint}; the rows are: "
              f"{', '.join(ROWS)}.", file=sys.stderr)  # fmt: skip
        return 2
    if args.list:
        for row, (what, overrides) in ROWS.items():
            print(f"{row:14} {what:42} {' '.join(overrides)}")
        return 0
    if not args.table_only:
        from museum.pipelines.paper import PipelineError, check_overrides

        try:
            for row in args.rows:  # every job of every row composes and validates before anything runs
                check_overrides([*ROWS[row][1], *args.overrides])
        except PipelineError as err:
            print(f"pipelines.mechanisms: {err}", file=sys.stderr)
            return 2
        for row in args.rows:
            start = time.perf_counter()
            print(
                f"[mechanisms] {row}: {ROWS[row][0]} ({' '.join(ROWS[row][1]) or 'no overrides'})", flush=True
            )
            status = run_row(args.out / row, row, args.learn_episodes, args.overrides)
            if status != 0:
                return status
            print(f"[mechanisms] {row} done in {time.perf_counter() - start:.0f} s", flush=True)
    print(f"[mechanisms] table: {write_table(args.out)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
