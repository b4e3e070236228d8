"""museum.bench: the kernel's multiple of the plain-Python step, and --scale's rates, are taken round by round."""

import pytest

import museum.bench as bench


def test_the_multiple_is_fastest_over_fastest_and_each_rounds_own_ratio_is_shown(monkeypatch):
    """Each round times the kernel's learn and apf 12/3 jobs, then the plain step. The multiple is the
    kernel's fastest round over the plain step's fastest (learn 32 M / 400 k = 80 here, apf 40); then the
    median and range of each round's own ratio (learn 80-120, median 100; apf 40-60, median 50)."""
    base = dict(episodes=2, steps=1000, workers=0, progress=False, resume=False)
    robot_steps = 2 * 1000 * 12
    plain = [100e3, 50e3, 200e3, 25e3, 400e3]
    learn, apf = [90, 100, 110, 120, 80], [45, 50, 55, 60, 40]
    jobs = iter(
        t
        for p, a, b in zip(plain, learn, apf, strict=True)
        for t in (robot_steps / (a * p), robot_steps / (b * p))
    )
    rates = iter(plain)
    monkeypatch.setattr(bench, "measure", lambda cfg, job_dir: next(jobs))
    monkeypatch.setattr(bench, "time_python_step", lambda scenario: next(rates))
    line = bench.multiples_line(base)
    assert (
        ": 400.0 k robot-steps/s, the fastest of 5 rounds; the kernel's learn 12/3 at its fastest is 80x"
        in line
    )
    assert "its apf 12/3 40x;" in line
    assert line.endswith("the median and range: learn 100x (80-120), apf 50x (40-60)")
    assert bench.RATIO_ROUNDS == len(plain)


def test_scale_keeps_each_sizes_fastest_run_over_rounds_of_every_size(capsys):
    """--scale times every size once per round, smallest first, and keeps each size's fastest run: a slow
    stretch of the machine costs each size one run, not all of one size's runs."""
    runs = {n: iter([1.0 * n, 3.0 * n, 2.0 * n]) for n in bench.SCALE_ROBOTS}
    calls = []

    def rate_of(n: int) -> float:
        calls.append(n)
        return next(runs[n])

    rates = bench.scale_rates(rate_of, rounds=3)
    assert calls == list(bench.SCALE_ROBOTS) * 3
    assert rates == {n: 3.0 * n for n in bench.SCALE_ROBOTS}
    assert "round 3 of 3" in capsys.readouterr().err


def test_mpe_timing_names_the_interpreters_own_error(capsys):
    """Without mpe2 (this venv), the line says what failed underneath, not just that it did."""
    import importlib.util
    import sys

    from museum.bench import time_mpe

    if importlib.util.find_spec("mpe2") is not None:
        pytest.skip("mpe2 is installed here")
    assert time_mpe(sys.executable, 0.1) is None
    assert "No module named 'mpe2'" in capsys.readouterr().err
