"""Analysis: stored logs -> tidy per-episode rows -> figures -> report. Never re-simulates."""
