"""pipelines.mechanisms: the study's rows reach the runs, and its table comes from their stored logs."""

import pytest

from museum.analysis.load import load_rows
from museum.pipelines.mechanisms import OPEN_CLAIMS, ROWS
from tests.conftest import run_module


def test_every_row_is_a_valid_set_of_overrides_of_a_known_mechanism():
    assert ROWS["baseline"][1] == []
    fields = {o.split("=")[0] for _, overrides in ROWS.values() for o in overrides}
    assert fields == {"behaviour.max_accel", "behaviour.max_turn_rate", "behaviour.contact_push",
                      "behaviour.contact_exponent", "learn.tracking_credit", "learn.contest_delay",
                      "learn.reselect_speed_exponent"}  # fmt: skip
    assert set(OPEN_CLAIMS) == {"fig2_weight_gap", "tracker_heterogeneous"}


def test_an_unknown_row_or_a_bad_override_is_named_before_anything_runs(tmp_path):
    r = run_module("museum.pipelines.mechanisms", "--out", tmp_path, "--rows", "M9")
    assert r.returncode == 2 and "no row 'M9'" in r.stderr and "M4_k2" in r.stderr
    r = run_module("museum.pipelines.mechanisms", "--out", tmp_path, "--rows", "M4", "episodes=3")
    assert r.returncode == 2 and "no row 'episodes=3' (Hydra overrides go before --rows)" in r.stderr
    r = run_module("museum.pipelines.mechanisms", "--out", tmp_path, "learn.alpha=7", "--rows", "M4")
    assert r.returncode == 2 and "learn.alpha=7" in r.stderr and "Traceback" not in r.stderr
    assert not any(tmp_path.iterdir())


@pytest.mark.slow
def test_a_row_runs_and_the_table_holds_every_row_run(tmp_path):
    """One row is run (a row is the paper's two sweeps: a second one would double the test's minute for the
    same code); a copy of its folder stands in for the baseline, so the table has two rows, in ROWS order,
    the second against the first's verdicts (the same logs: nothing changed). The row's sweeps run three arms
    (APF and both learners), enough for a job the row raises and one it leaves."""
    import shutil

    r = run_module("museum.pipelines.mechanisms", "--out", tmp_path, "--rows", "M4", "--learn-episodes", "4",
                   "episodes=2", "steps=400", "record.block_steps=100",
                   "hydra.sweeper.params.mode='apf,learn,learn_nc'", timeout=600)  # fmt: skip
    assert r.returncode == 0, r.stderr[-3000:]
    df, problems = load_rows([tmp_path / "M4" / "simplest"])
    assert not problems
    learn = df[df["mode"] == "learn"]
    # the row's override reached every job; the learning jobs were raised to 4 episodes, the others not
    assert (df["reselect_speed_exponent"] == 1.0).all()
    assert learn.groupby("job").size().tolist() == [4, 4, 4, 4]
    assert (df[df["mode"] != "learn"].groupby("job").size() == 2).all()
    assert (tmp_path / "M4" / "claims.md").read_text().startswith("2 episodes")  # the smallest job
    shutil.copytree(tmp_path / "M4", tmp_path / "baseline")
    r = run_module("museum.pipelines.mechanisms", "--out", tmp_path, "--table-only")
    assert r.returncode == 0, r.stderr[-3000:]
    table = (tmp_path / "mechanisms.md").read_text().splitlines()
    assert [line.split(" | ")[0] for line in table[2:]] == ["| baseline", "| M4"]
    assert table[3].endswith("| - |")  # no verdict changed from the baseline's
