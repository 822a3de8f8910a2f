# The two quick-start commands. Each sets up .venv (Python 3.11, from the package index)
# the first time, then runs.
PYTHON ?= python3
VENV := .venv
STAMP := $(VENV)/.installed

.PHONY: reproduce test test-fast benchmark

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/pip install --quiet --upgrade pip
	$(VENV)/bin/pip install --quiet -e '.[test]'
	touch $(STAMP)

reproduce: $(STAMP)   ## the main job: the paper's Section 6, figures and claims
	$(VENV)/bin/cosim reproduce --out runs/paper --force

test: $(STAMP)        ## the whole test suite
	$(VENV)/bin/python -m pytest

test-fast: $(STAMP)   ## the unit tests without the slow ones (tests/unit, -m "not slow")
	$(VENV)/bin/python -m pytest tests/unit -m "not slow"

benchmark: $(STAMP)   ## timing benchmarks: start-up, figure2 in every engine and the C floor (not tests)
	$(VENV)/bin/python benchmarks/bench_startup.py
	$(VENV)/bin/python benchmarks/bench_peers.py --skip-peers
