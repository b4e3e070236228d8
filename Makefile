# Two commands a researcher needs: `make paper` (set up, then the paper's whole protocol -- every mode,
# both teams, 3-12 robots -- and its report from the logs) and `make test` (set up, then the test suite).
# Both work on a machine with only Python 3.11+, git and make.
PYTHON ?= python3
VENV ?= .venv
EXTRAS ?= test,slurm,ray,mlflow
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: setup warm bytecode paper sweep test test-fast faults lint bench clean

# The install goes through uv, which resolves and fetches in parallel (26 s against pip's 120 s for this
# venv here); pip does it where uv cannot be installed. The launcher extras too: their tests run in CI.
# --compile-bytecode, as pip does by default: where PYTHONDONTWRITEBYTECODE is set (as on this machine), a
# venv without .pyc files compiles every module it imports from source in every process -- numba's alone
# took 2.1 s of a 2.5 s kernel import, against 0.7 s with them (docs/performance.md).
# TORCH (e.g. TORCH=torch==2.13.0) is installed by pip first, for the marl extra: pip takes a CPU build from
# its find-links where the machine has one (this kind of machine: torch 2.13.0's), and uv then keeps it;
# uv alone would take PyPI's default build, with CUDA, several GB. CI: EXTRAS=...,marl TORCH=torch==2.13.0.
TORCH ?=
$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	($(BIN)/pip install --quiet "uv>=0.5,<1" $(if $(TORCH),"$(TORCH)") && \
	  $(BIN)/uv pip install --quiet --compile-bytecode --python $(BIN)/python -e ".[$(EXTRAS)]") \
	  || $(BIN)/pip install --quiet -e ".[$(EXTRAS)]"
	touch $(STAMP)

# The checkout's own modules as .pyc (an editable install compiles none), for the same reason; compileall
# skips every file whose .pyc is current, and Python ignores a .pyc older than its source. Only a speed-up:
# a checkout where it cannot write (-) still runs.
bytecode: $(STAMP)
	-$(BIN)/python -m compileall -q museum analysis pipelines

# The simulator compiled into numba's cache (about a minute on 2 cores, once per machine), so the first
# run after the set-up starts at once; a line says so while it compiles.
warm: $(STAMP) bytecode
	$(BIN)/museum-run --warm

setup: $(STAMP) bytecode warm

# The main job: both paper presets (30 x 20000 steps per cell, MCAP logs), then the report.
paper: $(STAMP) bytecode
	$(BIN)/python -m pipelines.paper --out outputs/paper

# The four-mode sweep of the default configuration, with its report.
sweep: $(STAMP) bytecode
	$(BIN)/python -m museum.run -m mode=learn,apf,all,selective hydra.sweep.dir=outputs/sweep
	$(BIN)/python -m analysis.report outputs/sweep --out outputs/sweep/report

# The whole suite: everything but the deadline cases on every core (pytest-xdist), then those alone, on a
# quiet machine (`timed`: a stop within 1 s; a loaded machine would be measured, not museum). Each worker
# takes the next test as it frees up (--maxschedchunk 1), and the slow tests come first (tests/conftest.py),
# so no worker is left alone with a minute-long test at the end.
#
# PYTHONDONTWRITEBYTECODE is cleared for pytest, which keeps each test file's assertion-rewritten code in
# tests/__pycache__ only where Python writes bytecode: without it, every pytest process (each worker, then
# the timed run) rewrites and compiles all 30 test files again, 2 s of its 4 s collection.
test: $(STAMP) bytecode
	PYTHONDONTWRITEBYTECODE= $(BIN)/python -m pytest -n auto --maxschedchunk 1 -m "not timed"
	PYTHONDONTWRITEBYTECODE= $(BIN)/python -m pytest -m timed

# The suite without the slow tests (fault cases, wheel build, Ray), for the other interpreters in CI:
# make test-fast PYTHON=python3.13 VENV=.venv-3.13 EXTRAS=test; PYTEST_ARGS adds pytest options.
test-fast: $(STAMP) bytecode
	PYTHONDONTWRITEBYTECODE= $(BIN)/python -m pytest -m "not slow" $(PYTEST_ARGS)

# The fault-injection cases of docs/reliability.md, one line each (also part of `make test`).
faults: $(STAMP) bytecode
	$(BIN)/python -m tests.faults

lint: $(STAMP)
	$(BIN)/ruff check . && $(BIN)/ruff format --check .

bench: $(STAMP) bytecode
	$(BIN)/python -m museum.bench

clean:
	rm -rf $(VENV) outputs/sweep outputs/paper
