"""Delete and overwrite only what museum wrote: manifests (museum.files.written), --fresh through them, the
report's output set replaced whole, and outputs that are the command's own inputs refused."""

import os

import pytest

from museum.files.written import BOOKKEEPING, OutputSet, record, recorded, remove_recorded, unrecorded


def test_remove_recorded_deletes_exactly_what_the_manifests_name(tmp_path):
    ours = tmp_path / "job"
    (ours / "episodes").mkdir(parents=True)
    (ours / "episodes" / "ep_000.mcap").write_text("log")
    (ours / "summary.csv").write_text("csv")
    record(tmp_path, "job/")
    record(ours, "episodes/", "summary.csv")
    record(ours / "episodes", "ep_000.mcap")
    theirs = [ours / "notes.log", ours / "episodes" / "ep_001.mcap", tmp_path / "figure1.png"]
    for path in theirs:
        path.write_text("mine")
    (tmp_path / "empty").mkdir()
    assert sorted(unrecorded(tmp_path)) == sorted([*theirs, tmp_path / "empty"])
    left = remove_recorded(tmp_path)
    assert sorted(left) == sorted([*theirs, tmp_path / "empty"])
    assert all(p.read_text() == "mine" for p in theirs)
    assert not (ours / "summary.csv").exists() and not (ours / "episodes" / "ep_000.mcap").exists()
    for path in theirs:
        path.unlink()
    remove_recorded(tmp_path)
    assert not ours.exists()  # a folder museum made, emptied: gone
    assert (tmp_path / "empty").is_dir()  # one it did not make: kept


def test_a_link_named_in_a_manifest_is_not_followed_or_deleted(tmp_path):
    target = tmp_path / "precious.txt"
    target.write_text("mine")
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "report.md").symlink_to(target)
    record(tmp_path / "out", "report.md")
    assert remove_recorded(tmp_path / "out") == [tmp_path / "out" / "report.md"]
    assert target.read_text() == "mine"


def test_a_line_cut_short_by_a_crash_names_nothing(tmp_path):
    record(tmp_path, "a.csv")
    with open(tmp_path / ".museum_written", "a") as f:
        f.write("b.cs")  # the write of 'b.csv\\n' cut short
    assert recorded(tmp_path) == {"a.csv"}


def test_an_output_set_replaces_the_last_one_whole_and_removes_its_own_stale_files(tmp_path):
    first = OutputSet(tmp_path)
    for name in ("report.md", "fig2.png", "fig3.png"):
        first.put(name, name)
    first.commit()
    (tmp_path / "figure1.png").write_text("a user's figure")
    second = OutputSet(tmp_path)
    second.put("report.md", "new")
    second.put("fig2.png", "new")
    second.commit()
    assert sorted(p.name for p in tmp_path.iterdir() if not p.name.startswith(".")) == [
        "fig2.png",
        "figure1.png",
        "report.md",
    ]
    assert (tmp_path / "report.md").read_text() == "new"


def test_an_output_set_that_cannot_be_written_leaves_the_last_one_whole(tmp_path, monkeypatch):
    first = OutputSet(tmp_path)
    for name in ("report.md", "report.html", "fig2.png"):
        first.put(name, f"old {name}")
    first.commit()
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    real_open = open
    written = []

    def full_disk(path, mode="r", *args, **kw):
        if "w" in mode and str(path).endswith(f".tmp{os.getpid()}"):
            written.append(path)
            if len(written) == 2:
                raise OSError(28, "No space left on device")
        return real_open(path, mode, *args, **kw)

    monkeypatch.setattr("builtins.open", full_disk)
    second = OutputSet(tmp_path)
    for name in ("report.md", "report.html", "claims.md"):
        second.put(name, f"new {name}")
    with pytest.raises(OSError, match="No space"):
        second.commit()
    monkeypatch.undo()
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before


def test_the_report_removes_its_figures_that_no_longer_have_data_and_keeps_a_users(tmp_path, small_cfg):
    from museum.analysis.report import build_report
    from museum.jobs.job import run_job

    learn, apf = small_cfg("learn", steps=300), small_cfg("apf", steps=300)
    for cfg in (learn, apf):
        cfg.workers = 1
    run_job(learn, tmp_path / "runs" / "learn")
    run_job(apf, tmp_path / "runs" / "apf")
    out = tmp_path / "out"
    build_report([tmp_path / "runs"], out)
    assert (out / "fig6_learning_curves.png").is_file()
    (out / "figure1.png").write_text("a user's figure")
    build_report([tmp_path / "runs" / "apf"], out)  # no learning run: no Fig. 6 now
    assert not (out / "fig6_learning_curves.png").exists()
    assert (out / "figure1.png").read_text() == "a user's figure"


def test_a_report_into_one_of_its_inputs_is_refused(tmp_path, small_cfg, capsys):
    from museum.analysis.report import main
    from museum.jobs.job import run_job

    cfg = small_cfg("apf", steps=200)
    cfg.workers = 1
    run_job(cfg, tmp_path / "runs")
    before = sorted(p.name for p in (tmp_path / "runs").iterdir())
    assert main([str(tmp_path / "runs"), "--out", str(tmp_path / "runs")]) == 2
    assert "one of the report's inputs" in capsys.readouterr().err
    assert sorted(p.name for p in (tmp_path / "runs").iterdir()) == before


def test_every_file_a_job_writes_is_recorded(tmp_path):
    """A sweep's job dir, as Hydra and the job leave it: every file is in a manifest (so --fresh may remove
    it), nothing else is."""
    from tests.conftest import run_module

    done = run_module("museum.run", "-m", "mode=apf,learn", "episodes=2", "steps=100", "record=mcap_rerun",
                      f"hydra.sweep.dir={tmp_path}/sweep", "progress=false", cwd=tmp_path, timeout=180)  # fmt: skip
    assert done.returncode == 0, done.stderr
    from museum.analysis.load import load_rows

    load_rows([tmp_path / "sweep"], workers=1)  # the row caches beside the logs: museum's too
    assert unrecorded(tmp_path / "sweep") == []
    assert remove_recorded(tmp_path / "sweep") == []
    assert {p.name for p in (tmp_path / "sweep").iterdir()} <= set(BOOKKEEPING)  # its own manifest, at most
