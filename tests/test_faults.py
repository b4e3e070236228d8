"""The fault-injection cases of ``pipelines.faults`` (docs/reliability.md), one test each.

Real processes, signals and mounts; a case that needs root for a mount is skipped elsewhere."""

import pytest

from pipelines.faults import CASES, run_case
from tests.conftest import run_module


@pytest.mark.faults
@pytest.mark.slow
@pytest.mark.parametrize("case", CASES, ids=lambda c: f"{c.item}-{c.name}")
def test_fault_case(case):
    held, observed = run_case(case)
    if held is None:
        pytest.skip(observed)
    assert held, f"expected: {case.expected}\nobserved: {observed}"


def test_the_faults_command_lists_every_case():
    out = run_module("pipelines.faults", "--list")
    assert out.returncode == 0, out.stderr
    assert [line.split()[1].rstrip(":") for line in out.stdout.splitlines()] == [c.name for c in CASES]
