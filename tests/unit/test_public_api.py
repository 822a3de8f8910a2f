"""The public API (cosim.__all__) and what importing it costs: no heavy libraries."""
from __future__ import annotations

import subprocess
import sys
from importlib.metadata import version

import pytest

import cosim

HEAVY = ("control", "matplotlib", "scipy", "dask", "distributed", "fmpy")


def test_every_public_name_resolves_and_has_a_docstring():
    for name in cosim.__all__:
        value = getattr(cosim, name)
        if name != "__version__":
            assert value.__doc__, name


def test_version_comes_from_the_package_metadata():
    assert cosim.__version__ == version("cosim")


def test_lazy_names_are_the_real_functions():
    from cosim.analysis.linearize import linearize
    from cosim.api import load, run
    from cosim.fmi.exporter.package import export_fmu
    assert (cosim.load, cosim.run, cosim.export_fmu, cosim.linearize) == (
        load, run, export_fmu, linearize)


def test_an_unknown_name_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        cosim.nothing  # noqa: B018


@pytest.mark.parametrize("code", [
    "import cosim",
    "from cosim.core import Block",
    "import sys; sys.argv = ['cosim', '--help']\n"
    "from cosim.cli.main import main\ntry:\n    main()\nexcept SystemExit:\n    pass",
])
def test_importing_loads_no_heavy_library(code):
    probe = code + (f"\nimport sys\nprint('loaded:', "
                    f"' '.join(m for m in {HEAVY!r} if m in sys.modules))")
    result = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                            check=True)
    assert result.stdout.splitlines()[-1] == "loaded: ", result.stdout
