"""Parameters of a built block are read-only; Diagram.set checks a new value as the YAML's
are and builds the block again (cosim.core.parameters)."""
from __future__ import annotations

import pytest

import cosim
from cosim.core.errors import ParameterError


@pytest.fixture
def figure2(figure2_yaml):
    return cosim.load(figure2_yaml)


def test_setting_a_parameter_of_a_built_block_is_refused_and_says_how(figure2):
    with pytest.raises(ParameterError, match=r"block 'plant': parameter 'm2' cannot be "
                                             r"changed on a built block .* diagram\.set\("
                                             r"'plant\.m2', value\)"):
        figure2.blocks["plant"].p.m2 = -1
    with pytest.raises(ParameterError):
        del figure2.blocks["plant"].p.m2
    assert figure2.blocks["plant"].p.m2 > 0


def test_diagram_set_validates_as_yaml_does(figure2, figure2_yaml):
    with pytest.raises(ParameterError) as from_api:
        figure2.set("plant.m2", -1)
    with pytest.raises(ParameterError) as from_yaml:
        cosim.load(figure2_yaml, overrides={"plant.m2": -1})
    assert str(from_api.value) in str(from_yaml.value)
    assert str(from_api.value) == "block 'plant': parameter 'm2' must be > 0, got -1"
    with pytest.raises(ParameterError, match="parameter 'nope' is unknown"):
        figure2.set("plant.nope", 1.0)


def test_diagram_set_rebuilds_the_block_and_the_run_uses_the_new_value(figure2):
    old = figure2.blocks["vsc"]
    figure2.set("vsc.phi", 0.2)
    assert figure2.blocks["vsc"] is not old and figure2.blocks["vsc"].p.phi == [0.2, 0.2]
    assert old.p.phi == [0.1, 0.1]
    assert figure2.blocks["vsc"].source_line == old.source_line


def test_a_copied_or_pickled_block_keeps_its_parameters_read_only(figure2):
    import copy
    import pickle

    block = figure2.blocks["vsc"]
    for twin in (copy.copy(block), copy.deepcopy(block), pickle.loads(pickle.dumps(block))):
        assert twin.p.phi == [0.1, 0.1]
        with pytest.raises(ParameterError, match="cannot be changed on a built block"):
            twin.p.phi = 1.0
