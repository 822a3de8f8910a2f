"""A run traces each block's equations with their parameters as numbers once
(``cosim.codegen.contract.trace_blocks``, kept on the wiring): its checks, the generated
loop and the error estimate's kink rule share the traces."""
from __future__ import annotations

import cosim
from cosim.codegen import contract

CHAIN = """
simulation: {t_end: 0.1, step: 0.01}
blocks:
  source: {type: sine, amplitude: [1.0], frequency: [1.0]}
  shaped: {type: function, function: abs}
  lag: {type: transfer_function, cutoff: 10.0, gain: 1.0, size: 1}
connections:
  - [source.y, shaped.u]
  - [shaped.y, lag.u]
"""


def test_a_run_traces_each_block_with_numbers_once(monkeypatch):
    calls: list[str] = []
    original = contract.trace_equations

    def counted(block, parameters_as_symbols=True):
        if not parameters_as_symbols:
            calls.append(block.name)
        return original(block, parameters_as_symbols)

    monkeypatch.setattr(contract, "trace_equations", counted)
    diagram = cosim.diagram_from_text(CHAIN)
    results = cosim.run(diagram)
    assert results.summary["engine"] == "generated"
    assert "error_estimate" in results.summary               # its 2h run: a wiring of its own
    # the run (checks, loop, kink rule) once per block, the estimate's 2h run once
    assert sorted(calls) == sorted(["source", "shaped", "lag"] * 2)


def test_a_new_check_traces_again():
    """A wiring is made by each Diagram.check: a parameter set afterwards is traced."""
    diagram = cosim.diagram_from_text(CHAIN)
    first = contract.trace_blocks(diagram.check())
    diagram.set("lag.gain", 2.0)
    second = contract.trace_blocks(diagram.check())
    assert first is not second
    assert repr(first[2].outputs) == "[[mul(10.0, state[0])]]"
    assert repr(second[2].outputs) == "[[mul(20.0, state[0])]]"
