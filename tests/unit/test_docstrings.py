"""Every public module, class and function of cosim and blocks says what it is for.

Every module counts, at any depth (cosim.core.block, cosim.fmi.importer.events, ...); a
module is private if any part of its dotted name starts with "_" (cosim.__main__).
"""
from __future__ import annotations

import importlib
import inspect
import pkgutil

import pytest

import blocks
import cosim


def public_modules():
    """The dotted names of the public modules and packages of cosim and blocks, at any depth.

    walk_packages imports each package to look inside it; one that fails to import is still
    listed (its test then fails with the import error), only its own modules are not."""
    for package in (cosim, blocks):
        yield package.__name__
        for info in pkgutil.walk_packages(package.__path__, prefix=f"{package.__name__}.",
                                          onerror=lambda name: None):
            if not any(part.startswith("_") for part in info.name.split(".")):
                yield info.name


@pytest.mark.parametrize("name", sorted(public_modules()))
def test_public_objects_have_docstrings(name):
    module = importlib.import_module(name)
    assert inspect.getdoc(module), f"module {name} has no docstring"
    missing = []
    for attribute, value in vars(module).items():
        if attribute.startswith("_") or getattr(value, "__module__", None) != name:
            continue
        if inspect.isclass(value) or inspect.isfunction(value):
            if not inspect.getdoc(value):
                missing.append(attribute)
    assert not missing, f"{name}: no docstring on {', '.join(missing)}"
