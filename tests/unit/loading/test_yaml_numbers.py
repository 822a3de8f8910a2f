"""Numbers as a user writes them: YAML 1.2 floats in files, --set and --grid, with the
line map kept."""
from __future__ import annotations

import math

import pytest

import cosim

from cosim.loading.loader import parse_override
from cosim.loading.yamlsource import parse_yaml, read_value
from cosim.sweep.cases import parse_grid


@pytest.mark.parametrize("text, value", [
    ("1e-3", 0.001), ("5e-4", 0.0005), ("1.0e6", 1e6), ("1E+4", 1e4), ("-2.5e-1", -0.25),
    (".5", 0.5), ("2.", 2.0), ("1.5", 1.5), ("10", 10), ("-3", -3), ("1_000", 1000),
    ("0x10", 16), (".inf", math.inf), ("-.inf", -math.inf),
])
def test_numbers(text, value):
    assert read_value(text) == value and type(read_value(text)) is type(value)


@pytest.mark.parametrize("text", ["1e", "e5", "1.2.3", "fast", "1e-3s"])
def test_words_stay_words(text):
    assert read_value(text) == text


def test_nan_is_read_as_nan():
    assert math.isnan(read_value(".nan"))


def test_files_keep_their_lines():
    data, lines = parse_yaml("simulation:\n  step: 5e-4\n  t_end: 1.0e1\nblocks:\n"
                             "  a: {type: gain, k: [1e2, 2E-1]}\n", "d.yaml")
    assert data["simulation"] == {"step": 5e-4, "t_end": 10.0}
    assert data["blocks"]["a"]["k"] == [100.0, 0.2]
    assert lines.line("simulation", "t_end") == 3 and lines.line("blocks", "a", "k") == 5


def test_set_and_grid():
    assert parse_override("simulation.rtol=1e-10") == ("simulation.rtol", 1e-10)
    assert parse_override("estimator.p0=[1e0, 2e0]") == ("estimator.p0", [1.0, 2.0])
    assert parse_grid("simulation.step=1e-3,5e-4") == ("simulation.step", [1e-3, 5e-4])


def test_a_set_path_quotes_a_name_with_dots(tmp_path):
    """An FMU start value named with dots (``plant.m1``) is one key of a ``--set`` path when
    double-quoted: ``plant.parameters."plant.m1"=2``; unquoted the dots split it."""
    from cosim.loading.loader import apply_overrides, split_path

    assert split_path('plant.parameters."plant.m1"') == ["plant", "parameters", "plant.m1"]
    assert split_path("plant.parameters.plant.m1") == ["plant", "parameters", "plant", "m1"]
    data = {"blocks": {"plant": {"type": "fmu", "parameters": {}}}}
    changed = apply_overrides(data, {'plant.parameters."plant.m1"': 2.0}, "x.yaml")
    assert changed["blocks"]["plant"]["parameters"] == {"plant.m1": 2.0}
    with pytest.raises(cosim.DiagramError, match="double quote is not closed"):
        split_path('plant.parameters."plant.m1')
