# Two commands a researcher needs: `make paper` (set up, then the four-mode sweep and its report)
# and `make test` (set up, then the test suite). Both work on a machine with only Python 3.11+, git, make.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: setup paper sweep test lint bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e ".[test]"
	touch $(STAMP)

setup: $(STAMP)

# The main job: every control mode on the simplest scenario, then the report from the stored logs.
paper: $(STAMP)
	$(BIN)/python -m museum.run -m mode=learn,apf,all,selective hydra.sweep.dir=outputs/sweep
	$(BIN)/python -m analysis.report outputs/sweep --out outputs/sweep/report

test: $(STAMP)
	$(BIN)/python -m pytest

lint: $(STAMP)
	$(BIN)/ruff check . && $(BIN)/ruff format --check .

bench: $(STAMP)
	$(BIN)/python -m museum.bench

clean:
	rm -rf $(VENV) outputs/sweep
