"""BatchModel.vector: a case's derived slots (float_function) are substitute's, bit for bit."""
import random

import pytest

from cosim.codegen.symbolic import Symbol, constant, substitute
from cosim.loading.loader import load_diagram
from cosim.solvers.compiled_batch import batch_model

pytestmark = pytest.mark.needs_cc


def _by_substitute(model, p):
    mapping = {Symbol("p", (k,)): constant(float(p[k])) for k in range(model.n_base)}
    return [float(substitute(slot.derived, mapping).value)
            for slot in model.model.params[model.n_base:]]


def test_derived_slots_equal_substitutes(figure2_yaml):
    diagram = load_diagram(figure2_yaml, {"simulation.error_estimate": "none"})
    model = batch_model(diagram, diagram.check())
    assert len(model.model.params) > model.n_base            # figure2 has derived slots
    rng = random.Random(7)
    keys = sorted(model.slots)
    for _ in range(300):
        tunable: dict = {}
        for block, name in rng.sample(keys, rng.randint(1, len(keys))):
            slots = model.slots[(block, name)]
            scaled = [model.base[k] * rng.uniform(0.3, 3.0) for k, _ in slots]
            tunable.setdefault(block, {})[name] = \
                scaled if slots[0][1] is not None else scaled[0]
        p = model.vector(tunable)
        assert [v.hex() for v in p[model.n_base:]] == \
            [v.hex() for v in _by_substitute(model, p)]
