"""The fault-injection cases of ``pipelines.faults`` (docs/reliability.md), one test each.

Real processes, signals and mounts; a case that needs root for a mount is skipped elsewhere."""

import pytest

from pipelines.faults import CASES, run_case


@pytest.mark.faults
@pytest.mark.parametrize("case", CASES, ids=lambda c: f"{c.item}-{c.name}")
def test_fault_case(case):
    held, observed = run_case(case)
    if held is None:
        pytest.skip(observed)
    assert held, f"expected: {case.expected}\nobserved: {observed}"
