"""Caches that know their inputs: a cached row stands only for the same log content and row-reading code,
a report stage only for the same rows and code; anything else is made again, with one line saying so."""

import itertools
import json
import os
import shutil
import string

import pytest

from museum.analysis import load
from museum.analysis.load import CACHE, load_rows
from museum.config import ApfMode, Config
from museum.jobs.job import episode_path, run_job


@pytest.fixture
def two_tags(tmp_path):
    """Two jobs alike but for their tag, 'aa' and another of two letters, chosen so that their episode 1 logs
    are of one size and other content (a tag changes the summary's bytes, not always the file's size)."""
    run_job(Config(mode=ApfMode(), steps=200, episodes=2, workers=1, tag="aa"), tmp_path / "aa")
    size = episode_path(tmp_path / "aa", 1).stat().st_size
    # every two-letter tag but "aa" in turn (a few ms each): which one matches depends on the compressor's
    # output, so on the interpreter and library versions (one in ten to one in a hundred here)
    for tag in ("".join(pair) for pair in itertools.product(string.ascii_lowercase, repeat=2)):
        if tag == "aa":
            continue
        run_job(Config(mode=ApfMode(), steps=200, episodes=2, workers=1, tag=tag), tmp_path / tag)
        if episode_path(tmp_path / tag, 1).stat().st_size == size:
            if tag != "bb":
                (tmp_path / tag).rename(tmp_path / "bb")  # the tests name it "bb"
            break
        shutil.rmtree(tmp_path / tag)
    else:
        pytest.fail("no two-letter tag gave a log of the same size")
    a, b = episode_path(tmp_path / "aa", 1), episode_path(tmp_path / "bb", 1)
    assert a.stat().st_size == b.stat().st_size and a.read_bytes() != b.read_bytes()
    return tmp_path


def test_a_log_swapped_for_another_of_its_size_and_time_is_read_again(two_tags):
    rows, _ = load_rows([two_tags / "aa"], workers=1)  # caches the rows
    assert set(rows["tag"]) == {"aa"}
    log = episode_path(two_tags / "aa", 1)
    st = log.stat()
    shutil.copyfile(episode_path(two_tags / "bb", 1), log)
    os.utime(log, ns=(st.st_atime_ns, st.st_mtime_ns))
    assert (log.stat().st_size, log.stat().st_mtime_ns) == (st.st_size, st.st_mtime_ns)
    notes: list[str] = []
    rows, _ = load_rows([two_tags / "aa"], workers=1, notes=notes)
    tags = rows.set_index("episode")["tag"].to_dict()
    assert tags[0] == "aa" and tags[1] != "aa"
    assert len(notes) == 1 and "1 cached row(s) no longer matched" in notes[0]


def test_a_hand_edited_cached_row_is_read_again(two_tags):
    fresh, _ = load_rows([two_tags / "aa"], workers=1)
    cache = episode_path(two_tags / "aa", 0).parent / CACHE
    content = json.loads(cache.read_text())
    content["ep_000.mcap"]["row"]["waste_pct"] = 0.0
    cache.write_text(json.dumps(content))
    notes: list[str] = []
    rows, _ = load_rows([two_tags / "aa"], workers=1, notes=notes)
    assert list(rows["waste_pct"]) == list(fresh["waste_pct"]) and fresh["waste_pct"].iloc[0] != 0.0
    assert len(notes) == 1


def test_rows_cached_by_other_row_reading_code_are_read_again(two_tags, monkeypatch):
    load_rows([two_tags / "aa"], workers=1)
    calls = []
    real = load._safe_row
    monkeypatch.setattr(load, "_safe_row", lambda p: calls.append(p) or real(p))
    load_rows([two_tags / "aa"], workers=1)
    assert calls == []  # the same code and logs: every row from the cache
    monkeypatch.setattr(load, "rows_code", lambda: "another version of analysis/load.py")
    notes: list[str] = []
    load_rows([two_tags / "aa"], workers=1, notes=notes)
    assert len(calls) == 2 and "2 cached row(s)" in notes[0]


def test_the_row_code_digest_covers_every_module_that_shapes_a_row():
    root = os.path.dirname(os.path.dirname(load.__file__))
    assert all(os.path.isfile(os.path.join(root, name)) for name in load.ROW_SOURCES)
    assert {"analysis/load.py", "logs/reader.py"} <= set(load.ROW_SOURCES)  # within the museum package


def test_a_hand_edited_report_stage_is_made_again_and_the_report_equals_a_cold_one(two_tags, capsys):
    from museum.analysis.report import main
    from museum.analysis.stage_cache import CACHE_FILE

    out = two_tags / "out"
    assert main([str(two_tags / "aa"), "--out", str(out)]) == 0
    cold = (out / "report.md").read_bytes()
    cache = out / CACHE_FILE
    content = json.loads(cache.read_text())
    content["entries"]["claims"]["value"]["missing"] = []  # a hand edit of what the claims lack
    cache.write_text(json.dumps(content))
    capsys.readouterr()
    assert main([str(two_tags / "aa"), "--out", str(out)]) == 0
    assert "failed its check for claims" in capsys.readouterr().err
    assert (out / "report.md").read_bytes() == cold
