"""museum.bench: the kernel's multiple of the plain-Python step is taken round by round."""

import museum.bench as bench


def test_the_multiple_is_the_median_of_each_rounds_own_ratio(monkeypatch):
    """Each round times the kernel's learn and apf 12/3 jobs, then the plain step; the printed multiple is
    the median of the rounds' own ratios (learn 80-120 here: median 100), with their range. The median
    kernel rate over the median plain rate would be 90: the machine's speed differs between rounds."""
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
    assert ": 100.0 k robot-steps/s; the kernel's learn 12/3 is 100x that (rounds: 80-120)" in line
    assert "its apf 12/3 50x (40-60)" in line
    assert bench.RATIO_ROUNDS == len(plain)
