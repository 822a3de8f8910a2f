"""Every public module, class and function of cosim and blocks says what it is for."""
from __future__ import annotations

import importlib
import inspect
import pkgutil

import pytest

import blocks
import cosim


def public_modules():
    for package in (cosim, blocks):
        yield package.__name__
        for info in pkgutil.iter_modules(package.__path__):
            if not info.name.startswith("_"):
                yield f"{package.__name__}.{info.name}"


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
