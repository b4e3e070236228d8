"""Episode logs: MCAP is the source of truth (``schemas``, ``wire``, ``writer``, ``reader``); rerun is a view
of it (``rerun_view``).

It may import the model (what an episode holds), ``museum.config`` and ``museum.files``, never the jobs
that write the logs or the analysis that reads them (``tests/test_layout.py``).
"""
