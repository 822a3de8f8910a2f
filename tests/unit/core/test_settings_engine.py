"""The engine setting: one key, contradictions refused naming both settings, old keys named."""
from __future__ import annotations

import pytest

from cosim.core.errors import SettingError
from cosim.core.settings import ENGINES, SimulationSettings


@pytest.mark.parametrize("engine", ENGINES)
def test_each_engine_is_accepted_with_the_cosim_solver(engine):
    assert SimulationSettings.from_dict({"engine": engine}).engine == engine


def test_unset_engine_means_chosen_per_diagram():
    assert SimulationSettings.from_dict({}).engine is None


@pytest.mark.parametrize("values, named", [
    ({"engine": "compiled", "solver": "monolithic"}, ["'engine'", "'solver' is monolithic"]),
    ({"engine": "generated", "solver": "monolithic"}, ["'engine'", "'solver' is monolithic"]),
    ({"engine": "generated", "coupling": "gauss-seidel"}, ["'engine'", "gauss-seidel"]),
    ({"engine": "compiled", "coupling": "gauss-seidel"}, ["'engine'", "gauss-seidel"]),
    ({"engine": "fast"}, ["'engine'", "generated, interpreted, compiled"]),
])
def test_contradictory_or_unknown_engines_name_both_settings(values, named):
    with pytest.raises(SettingError) as raised:
        SimulationSettings.from_dict(values)
    for text in named:
        assert text in str(raised.value)


def test_interpreted_engine_runs_gauss_seidel():
    settings = SimulationSettings.from_dict({"engine": "interpreted", "coupling": "gauss-seidel"})
    assert (settings.engine, settings.coupling) == ("interpreted", "gauss-seidel")


@pytest.mark.parametrize("old, new", [("loop", "simulation.engine"),
                                      ("compiled", "simulation.engine: compiled")])
def test_old_keys_name_the_new_one(old, new):
    with pytest.raises(SettingError, match=f"'{old}' was replaced: write {new}"):
        SimulationSettings.from_dict({old: True if old == "compiled" else "interpreted"})
