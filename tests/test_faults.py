"""The fault-injection cases of ``tests.faults`` (docs/reliability.md), one test each.

Real processes, signals and mounts; a case that needs root for a mount is skipped elsewhere."""

from pathlib import Path

import pytest

from tests.conftest import run_module
from tests.faults import CASES, run_case


@pytest.mark.faults
@pytest.mark.slow
@pytest.mark.parametrize(
    "case",
    [pytest.param(c, marks=[pytest.mark.timed] if c.timed else []) for c in CASES],
    ids=lambda c: f"{c.item}-{c.name}",
)
def test_fault_case(case):
    held, observed = run_case(case)
    if held is None:
        pytest.skip(observed)
    assert held, f"expected: {case.expected}\nobserved: {observed}"


def test_the_faults_command_lists_every_case():
    out = run_module("tests.faults", "--list", cwd=Path(__file__).parents[1])
    assert out.returncode == 0, out.stderr
    assert [line.split()[1].rstrip(":") for line in out.stdout.splitlines()] == [c.name for c in CASES]


def test_every_case_with_a_deadline_runs_alone_and_no_other():
    """A case that promises 'within N s' is ``timed`` (``make test`` runs it alone, after the rest), so a
    new deadline is not measured on a machine busy with the parallel part of the suite."""
    import re

    deadline = {c.name for c in CASES if re.search(r"within \d+(\.\d+)? s\b", c.expected)}
    assert deadline and deadline == {c.name for c in CASES if c.timed}
