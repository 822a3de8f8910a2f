"""Shared fixtures: the repository's folders, small diagrams written to temporary files, and
CLI runs.

Paths are fixtures (``repo_root``, ``diagrams_dir``, ``figure2_yaml``, ``fmus_dir``), not
constants to import: test modules never import this file. Plain helper functions live in
helper modules imported normally (``tests.fmu_helpers``).

Markers (registered in pyproject.toml, ``--strict-markers``): ``slow`` (more than about
3 s on a 2-core machine, counting a module fixture the test needs), ``needs_cc`` (compiles C:
FMU export, the compiled engine, the test FMUs of tests/fmus/) and ``needs_fmutool`` (runs
the ``fmutool`` command of fmu-manipulation-toolbox).

In parallel (``make test``: 2 workers, ``--dist loadgroup``, pytest-xdist) the tests of a
file that use a module (class, package) fixture run on one worker, in their order, so the
fixture is built once: each is put in its file's group (``pytest_collection_modifyitems``
below); the other tests go one by one to whichever worker is free. A test that must share a
worker with tests of other files is marked ``@pytest.mark.xdist_group("<name>")``. The
files are handed out heaviest first (by their ``slow`` and ``needs_cc`` marks), so the last
work to start is short.
"""
from __future__ import annotations

import textwrap
from collections import defaultdict
from pathlib import Path

import pytest

from cosim.cli.main import main


#: a test's estimated seconds on a 2-core machine, by its marks, for the order the workers
#: take the tests in (only the order depends on it)
COST_SLOW, COST_CC, COST_OTHER = 8.0, 2.0, 0.1


def _cost(item: pytest.Item) -> float:
    if item.get_closest_marker("slow"):
        return COST_SLOW
    return COST_CC if item.get_closest_marker("needs_cc") else COST_OTHER


def _shares_a_fixture(item: pytest.Item) -> bool:
    """Whether the test uses a fixture built once for several tests (module, class or
    package scope, or session scope defined outside a conftest.py)."""
    info = getattr(item, "_fixtureinfo", None)
    for definitions in (info.name2fixturedefs.values() if info else ()):
        definition = definitions[-1]
        if definition.scope in ("module", "class", "package") or (
                definition.scope == "session"
                and not definition.func.__module__.endswith("conftest")):
            return True
    return False


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Under pytest-xdist (``--dist loadgroup --no-loadscope-reorder``): a test without an
    ``xdist_group`` mark that shares a fixture (``_shares_a_fixture``) goes in its file's
    group, so one worker runs the file's such tests and builds the fixture once; the
    others go wherever a worker is free. The files are ordered heaviest first (the
    scheduler hands the work out in this order), the tests of a file keeping theirs."""
    if not hasattr(config, "workerinput"):       # not a pytest-xdist worker
        return
    costs: dict[str, float] = defaultdict(float)
    for item in items:
        file = item.nodeid.split("::", 1)[0]
        if item.get_closest_marker("xdist_group") is None and _shares_a_fixture(item):
            item.add_marker(pytest.mark.xdist_group(file))
        costs[file] += _cost(item)
    files = list(dict.fromkeys(item.nodeid.split("::", 1)[0] for item in items))
    rank = {name: (-costs[name], index) for index, name in enumerate(files)}
    items.sort(key=lambda item: rank[item.nodeid.split("::", 1)[0]])


@pytest.fixture(scope="session")
def repo_root() -> Path:
    """The repository's root folder (the one holding cosim/, blocks/ and diagrams/)."""
    return Path(__file__).resolve().parent.parent


@pytest.fixture(scope="session")
def diagrams_dir(repo_root) -> Path:
    """The example diagrams: <repo>/diagrams."""
    return repo_root / "diagrams"


@pytest.fixture(scope="session")
def figure2_yaml(diagrams_dir) -> Path:
    """The paper's Figure 2 diagram: <repo>/diagrams/figure2.yaml."""
    return diagrams_dir / "figure2.yaml"


@pytest.fixture(scope="session")
def fmus_dir(repo_root) -> Path:
    """The FMUs of the swap-in diagrams and their recipe: <repo>/fmus."""
    return repo_root / "fmus"


@pytest.fixture
def write_yaml(tmp_path):
    """Write dedented YAML text to a file in tmp_path and return its path."""
    def write(text: str, name: str = "diagram.yaml") -> Path:
        path = tmp_path / name
        path.write_text(textwrap.dedent(text).lstrip("\n"))
        return path
    return write


@pytest.fixture
def cli(capsys):
    """Run the cosim command; return (exit code, stdout, stderr)."""
    def run(*args: str):
        code = main([str(a) for a in args])
        captured = capsys.readouterr()
        return code, captured.out, captured.err
    return run
