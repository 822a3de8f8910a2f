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

# both cores (pytest-xdist: a worker a core, at most 2); the tests of a file on one worker,
# the files heaviest first (tests/conftest.py)
PARALLEL := -n auto --maxprocesses 2 --dist loadgroup --no-loadscope-reorder

test: $(STAMP)        ## the whole test suite, on 2 workers
	$(VENV)/bin/python -m pytest $(PARALLEL)

test-fast: $(STAMP)   ## the unit tests without the slow ones (tests/unit, -m "not slow")
	$(VENV)/bin/python -m pytest $(PARALLEL) tests/unit -m "not slow"

benchmark: $(STAMP)   ## timing benchmarks: start-up, figure2 in every engine and the C floor (not tests)
	$(VENV)/bin/python benchmarks/bench_startup.py
	$(VENV)/bin/python benchmarks/bench_peers.py --skip-peers
