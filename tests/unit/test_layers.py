"""The import layering of cosim and blocks.

Two independent checks of the import graph of ``cosim/`` and ``blocks/``:

* the import-linter contracts in ``.importlinter`` at the repository root (a ``layers``
  contract cli > paper|sweep > analysis > loading > blocks|ssp > fmi > solvers > codegen|output >
  core, and ``forbidden`` contracts: blocks imports only cosim.core of the engine, only
  cosim.loading imports blocks, nothing but cosim.__main__ imports cosim.cli), run by
  ``lint-imports`` in a subprocess;
* a cycle check written here: every ``import`` of every ``.py`` file, at module level or
  inside a function, read with ``ast``, makes a networkx graph of module -> module, which
  must have no cycle.

Each check is also run on a copy of the tree with a deliberately wrong import, to show that
it fails there. Neither imports the code it checks.
"""
from __future__ import annotations

import ast
import configparser
import itertools
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import networkx as nx

PACKAGES = ("cosim", "blocks")
CONFIG_NAME = ".importlinter"


def _find_root() -> Path:
    """The repository root: the nearest folder above this file holding the contracts."""
    for folder in Path(__file__).resolve().parents:
        if (folder / CONFIG_NAME).is_file() and (folder / "cosim").is_dir():
            return folder
    raise RuntimeError(f"no {CONFIG_NAME} with a cosim/ beside it above {__file__}")


ROOT = _find_root()


# ---------------------------------------------------------------------------------------------
# import-linter

def contract_names(config: Path) -> dict[str, str]:
    """Contract id -> contract name, as written in an import-linter INI file."""
    parser = configparser.ConfigParser()
    parser.read(config)
    prefix = "importlinter:contract:"
    return {section[len(prefix):]: parser[section].get("name", section[len(prefix):])
            for section in parser.sections() if section.startswith(prefix)}


def run_lint_imports(base: Path) -> subprocess.CompletedProcess:
    """Run ``lint-imports`` on the packages under *base*, with *base*'s ``.importlinter``.

    The subprocess starts in *base* with only *base* on PYTHONPATH, so grimp (which finds the
    root packages through ``importlib.util.find_spec``, i.e. sys.path first) analyses the
    files under *base*, not whatever cosim is installed in the venv.
    """
    env = dict(os.environ, PYTHONPATH=str(base), NO_COLOR="1", TERM="dumb", COLUMNS="200")
    env.pop("FORCE_COLOR", None)
    script = Path(sys.executable).with_name("lint-imports")
    command = ([str(script)] if script.is_file() else
               [sys.executable, "-c", "import sys; from importlinter.cli import "
                "lint_imports_command; sys.exit(lint_imports_command())"])
    return subprocess.run(command + ["--no-cache", "--no-logo", str(base / CONFIG_NAME)],
                          cwd=base, env=env, capture_output=True, text=True, timeout=120)


def _report(result: subprocess.CompletedProcess) -> str:
    return f"lint-imports exited {result.returncode}\n{result.stdout}\n{result.stderr}"


def test_import_contracts_are_kept():
    names = contract_names(ROOT / CONFIG_NAME)
    assert {"layers", "blocks-core-only", "no-cli-imports"} <= set(names)
    result = run_lint_imports(ROOT)
    report = _report(result)
    assert result.returncode == 0, "import contracts broken:\n" + report
    assert f"Contracts: {len(names)} kept, 0 broken." in result.stdout, report
    for name in names.values():
        assert f"{name} KEPT" in result.stdout, report


# ---------------------------------------------------------------------------------------------
# the cycle check

def module_files(base: Path) -> dict[str, Path]:
    """Module name -> file, for every .py file of the packages under *base*.

    A package's ``__init__.py`` stands for the package itself (``cosim/core/__init__.py`` is
    ``cosim.core``).
    """
    modules = {}
    for package in PACKAGES:
        for path in sorted((base / package).rglob("*.py")):
            parts = list(path.relative_to(base).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            modules[".".join(parts)] = path
    return modules


def _known_prefix(name: str, modules) -> str | None:
    """The longest leading part of the dotted *name* that is one of *modules*."""
    parts = name.split(".")
    for end in range(len(parts), 0, -1):
        candidate = ".".join(parts[:end])
        if candidate in modules:
            return candidate
    return None


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _nodes(node: ast.AST, where: str = ""):
    """Every node under *node* with where it stands: "", "in a function" or "TYPE_CHECKING"."""
    if isinstance(node, ast.If) and _is_type_checking(node.test):
        for child in node.body:
            yield from _nodes(child, "TYPE_CHECKING")
        for child in node.orelse:
            yield from _nodes(child, where)
        return
    yield node, where
    if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)) and not where:
        where = "in a function"
    for child in ast.iter_child_nodes(node):
        yield from _nodes(child, where)


def imports_of(module: str, path: Path, modules) -> list[tuple[str, int, str]]:
    """(imported module, line, where) for every import of *modules* made in *path*.

    Every ``import`` statement counts: at module level, inside functions and classes, under
    ``if TYPE_CHECKING:`` or ``try:``; *where* only says which ("" for module level, "in a
    function", "TYPE_CHECKING"). Relative imports are resolved; ``from X import Y`` is an
    import of the module ``X.Y`` if there is one, else of ``X``. Imports made by
    ``importlib.import_module`` are not seen.
    """
    is_package = path.name == "__init__.py"
    found = []
    for node, where in _nodes(ast.parse(path.read_text(encoding="utf-8"), filename=str(path))):
        if isinstance(node, ast.Import):
            for alias in node.names:
                target = _known_prefix(alias.name, modules)
                if target:
                    found.append((target, node.lineno, where))
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                package = module if is_package else module.rpartition(".")[0]
                parts = package.split(".")
                if node.level > 1:
                    parts = parts[:len(parts) - (node.level - 1)]
                source = ".".join(parts + ([node.module] if node.module else []))
            else:
                source = node.module or ""
            for alias in node.names:
                submodule = f"{source}.{alias.name}"
                target = submodule if submodule in modules else _known_prefix(source, modules)
                if target:
                    found.append((target, node.lineno, where))
    return sorted(dict.fromkeys(found), key=lambda item: item[1])   # once per line


def import_graph(base: Path) -> nx.DiGraph:
    """The module -> module import graph of the packages under *base*.

    Each edge's ``sites`` lists the ``file:line`` of the imports that make it (marked
    ``[in a function]`` or ``[TYPE_CHECKING]`` where they are; all count). A module's
    import of itself is left out (it makes no cycle between modules).
    """
    modules = module_files(base)
    graph = nx.DiGraph()
    graph.add_nodes_from(modules)
    for module, path in modules.items():
        for target, line, where in imports_of(module, path, modules):
            if target == module:
                continue
            if not graph.has_edge(module, target):
                graph.add_edge(module, target, sites=[])
            site = f"{path.relative_to(base)}:{line}" + (f" [{where}]" if where else "")
            graph.edges[module, target]["sites"].append(site)
    return graph


def import_cycles(graph: nx.DiGraph, limit: int = 50) -> list[list[str]]:
    """Up to *limit* simple cycles of *graph*, each a list of modules."""
    return [list(cycle) for cycle in itertools.islice(nx.simple_cycles(graph), limit)]


def describe_cycle(graph: nx.DiGraph, cycle: list[str]) -> str:
    """One line per import of the cycle: ``a -> b  (a's file:line, ...)``."""
    lines = []
    for importer, imported in zip(cycle, cycle[1:] + cycle[:1]):
        sites = ", ".join(graph.edges[importer, imported]["sites"])
        lines.append(f"  {importer} -> {imported}  ({sites})")
    return "\n".join(lines)


def test_no_import_cycles():
    graph = import_graph(ROOT)
    assert graph.number_of_nodes() > 50 and graph.number_of_edges() > 100, \
        "the import graph looks too small: were the packages found?"
    cycles = import_cycles(graph)
    assert not cycles, "import cycles in the real tree:\n" + "\n\n".join(
        describe_cycle(graph, cycle) for cycle in cycles)


# ---------------------------------------------------------------------------------------------
# both checks fail on a copy of the tree with deliberately wrong imports

def copy_tree(destination: Path) -> Path:
    for package in PACKAGES:
        shutil.copytree(ROOT / package, destination / package,
                        ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    shutil.copy(ROOT / CONFIG_NAME, destination / CONFIG_NAME)
    return destination


def append(path: Path, text: str) -> int:
    """Append *text* (one line) to *path*; return its line number."""
    source = path.read_text(encoding="utf-8")
    if not source.endswith("\n"):
        source += "\n"
    path.write_text(source + text + "\n", encoding="utf-8")
    return source.count("\n") + 1


def test_contracts_break_on_wrong_imports(tmp_path):
    base = copy_tree(tmp_path)
    # the layers: core (bottom) imports solvers, at module level
    core_line = append(base / "cosim/core/block.py",
                       "from cosim.solvers import run  # deliberately wrong")
    # blocks imports a part of cosim other than cosim.core, inside a function
    blocks_line = append(base / "blocks/linear.py",
                         "def _wrong():\n    from cosim.solvers.run import run  # deliberately wrong")
    # an engine package other than cosim.loading imports blocks
    append(base / "cosim/paper/report.py", "import blocks  # deliberately wrong")
    # a module other than cosim.__main__ imports cosim.cli (relative import)
    append(base / "cosim/output/writer.py", "from ..cli import common  # deliberately wrong")
    append(base / "cosim/__init__.py", "from cosim.cli.main import main  # deliberately wrong")

    found = subprocess.run(
        [sys.executable, "-c", "import importlib.util as u; "
         "print(u.find_spec('cosim').origin); print(u.find_spec('blocks').origin)"],
        cwd=base, env=dict(os.environ, PYTHONPATH=str(base)),
        capture_output=True, text=True, timeout=60)
    origins = found.stdout.split()
    assert len(origins) == 2 and all(Path(o).is_relative_to(base) for o in origins), \
        f"the copy would not be analysed: {found.stdout}{found.stderr}"

    result = run_lint_imports(base)
    report = _report(result)
    print(report)
    assert result.returncode != 0, report
    names = contract_names(base / CONFIG_NAME)
    for name in names.values():
        assert f"{name} BROKEN" in result.stdout, f"{name!r} not broken:\n{report}"
    assert f"Contracts: 0 kept, {len(names)} broken." in result.stdout, report
    # the layers contract names the wrong import, at its line in the copy
    assert "cosim.core is not allowed to import cosim.solvers" in result.stdout, report
    assert re.search(rf"cosim\.core\.block -> cosim\.solvers\.run \(l\.{core_line}\)",
                     result.stdout), report
    assert re.search(rf"blocks\.linear -> cosim\.solvers\.run \(l\.{blocks_line + 1}\)",
                     result.stdout), report


def test_cycle_check_finds_a_cycle(tmp_path):
    base = copy_tree(tmp_path)
    # errors imports block inside a function (relative); block imports errors
    append(base / "cosim/core/errors.py",
           "def _cycle():\n    from .block import Block  # deliberately creates a cycle")
    append(base / "cosim/core/block.py", "from cosim.core import errors  # deliberately")
    graph = import_graph(base)
    cycles = import_cycles(graph)
    wanted = {"cosim.core.block", "cosim.core.errors"}
    assert any(set(cycle) == wanted for cycle in cycles), cycles
    cycle = next(c for c in cycles if set(c) == wanted)
    description = describe_cycle(graph, cycle)
    print(description)
    assert "cosim/core/errors.py:" in description and "cosim/core/block.py:" in description


def test_import_collection_resolves_imports(tmp_path):
    """imports_of: relative, function-level, ``from X import module`` and unknown names."""
    package = tmp_path / "cosim" / "sub"
    package.mkdir(parents=True)
    (tmp_path / "cosim" / "__init__.py").write_text("")
    (package / "__init__.py").write_text("from . import a\n")
    (package / "a.py").write_text("x = 1\n")
    (package / "b.py").write_text(
        "import os\n"
        "from .a import x\n"
        "def f():\n"
        "    from .. import sub\n"
        "    import cosim.sub.a as alias\n"
        "    from cosim.sub import nothing\n"
        "if TYPE_CHECKING:\n"
        "    from cosim.sub.a import x, y\n"
        "else:\n"
        "    from cosim import sub\n")
    (tmp_path / "blocks").mkdir()
    (tmp_path / "blocks" / "__init__.py").write_text("from cosim.sub import *\n")
    modules = module_files(tmp_path)
    assert set(modules) == {"cosim", "cosim.sub", "cosim.sub.a", "cosim.sub.b", "blocks"}
    function = "in a function"
    assert imports_of("cosim.sub.b", modules["cosim.sub.b"], modules) == [
        ("cosim.sub.a", 2, ""), ("cosim.sub", 4, function), ("cosim.sub.a", 5, function),
        ("cosim.sub", 6, function), ("cosim.sub.a", 8, "TYPE_CHECKING"), ("cosim.sub", 10, "")]
    assert imports_of("cosim.sub", modules["cosim.sub"], modules) == [("cosim.sub.a", 1, "")]
    assert imports_of("blocks", modules["blocks"], modules) == [("cosim.sub", 1, "")]


def test_modules_named_by_strings_respect_the_layers():
    """Imports by ``importlib`` are invisible to both checks above: the registries that do
    them may name only modules of their own package (or, for the package's lazy API, any
    layer but the command line)."""
    import cosim
    from cosim.cli.main import COMMAND_MODULES
    from cosim.solvers.run import RUNNERS

    assert all(module.startswith("cosim.solvers.") for module, _ in RUNNERS.values())
    assert all(module.startswith("cosim.cli.") for module in COMMAND_MODULES)
    assert not any(module.startswith("cosim.cli") for module, _ in cosim._LAZY.values())
