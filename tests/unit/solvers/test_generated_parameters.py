"""The generated Python loop takes the tunable parameters at run time (issue 26): one loop
per diagram structure, its source free of the parameters' values, the numbers those of
the interpreted engine bit for bit."""
from __future__ import annotations

import numpy as np

import cosim
from cosim.solvers import generated
from cosim.solvers.plan import block_roles

SHORT = {"simulation.t_end": 0.3, "simulation.error_estimate": "none"}


def _loop(diagram):
    wiring = diagram.check()
    roles = block_roles(diagram, wiring)
    recorded = [(i, p, slice(None)) for i, b in enumerate(wiring.blocks)
                for p in range(len(b.output_ports))]
    return generated.generate_continuous_loop(wiring, roles, recorded, 1,
                                              diagram.settings.step)


def test_new_parameter_values_reuse_the_loop_and_stay_out_of_its_source(figure2_yaml):
    first = _loop(cosim.load(figure2_yaml, {**SHORT, "vsc.phi": 0.123456789,
                                            "plant.m2": 2.71828}))
    second = _loop(cosim.load(figure2_yaml, {**SHORT, "vsc.phi": 0.2, "plant.m2": 1.5}))
    assert first.function is second.function and first.source == second.source
    assert first.parameters != second.parameters
    assert 0.123456789 in first.parameters
    for text in ("0.123456789", repr(1 / 0.123456789), "2.71828"):
        assert text not in first.source


def test_each_value_gives_the_interpreted_engines_numbers_bit_for_bit(figure2_yaml):
    for phi, m2 in ((0.05, 1.0), (0.3, 2.5)):
        values = {**SHORT, "vsc.phi": phi, "plant.m2": m2}
        fast = cosim.run(cosim.load(figure2_yaml, values))
        slow = cosim.run(cosim.load(figure2_yaml, {**values,
                                                   "simulation.engine": "interpreted"}))
        assert fast.summary["engine"] == "generated"
        for name in slow.signals:
            assert np.array_equal(fast[name], slow[name]), (phi, m2, name)
