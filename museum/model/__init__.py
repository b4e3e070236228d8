"""The model: one episode of the museum problem, and nothing about files, logs, Hydra or jobs.

It owns the compiled kernel (``kernel``) and its plain-Python twin (``reference``), the arrays and codes
they share (``kernel_data``), the learning states (``states``), the random draws (``pcg64``,
``ziggurat``), the metrics (``metrics``), an episode's set-up from a config (``episode``), the code's
identity (``provenance``) and how the kernel is compiled and cached (``jit_cache``). ``python_step`` is the
plain-Python step the benchmark measures the kernel against.

It may import ``museum.config`` and ``museum.files`` (atomic writes of the compile cache's stamp), and
nothing else of museum: data flows out of it, never back in (``tests/test_layout.py`` holds this).
"""
