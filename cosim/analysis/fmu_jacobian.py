"""A model-exchange FMU's Jacobians from its directional derivatives.

An FMU that declares ``providesDirectionalDerivative`` (FMI 2) or
``providesDirectionalDerivatives`` (FMI 3) is put at the operating point through the block
contract (``derivatives(m, t, x, u)`` sets time, inputs and states), then asked for one
column at a time: ``fmi2GetDirectionalDerivative`` / ``fmi3GetDirectionalDerivative`` with
the unknowns (state derivatives, then the output variables in port order), the known (one
state or input variable) and a seed of 1. An FMU that does not provide them, or whose ports
hold arrays (FMI 3) or non-float variables, gets ``None``: the caller falls back to finite
differences and says so.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

from cosim.core.errors import LinearizationError
from cosim.core.mathops import FLOAT_MATH


def provides_directional_derivatives(block) -> bool:
    """Whether the FMU behind ``block`` says it provides directional derivatives (FMI 2
    ``providesDirectionalDerivative``; FMI 3 ``providesDirectionalDerivatives``, read from
    modelDescription.xml here: fmpy 0.3 reads the FMI 2 name only, so for an FMI 3 FMU its
    flag is always False)."""
    me = getattr(block.fmu.description, "modelExchange", None)
    if me is None:
        return False
    if block.fmu.version == 3:
        return _fmi3_flag(block.fmu.path)
    return bool(getattr(me, "providesDirectionalDerivative", False))


def _fmi3_flag(path) -> bool:
    """``providesDirectionalDerivatives`` of the <ModelExchange> element of an FMI 3 FMU's
    modelDescription.xml (screened as when it was opened: sizes, members)."""
    import zipfile
    from pathlib import Path
    from xml.etree import ElementTree

    from cosim.fmi.importer.screening import screened_model_description

    with zipfile.ZipFile(path) as archive:
        xml = screened_model_description(Path(path), archive)
    element = ElementTree.fromstring(xml).find("ModelExchange")
    return element is not None and element.get("providesDirectionalDerivatives") in ("true", "1")


def _scalar_vrs(ports) -> list[int] | None:
    """One value reference per element, or None if a port holds an array or a non-float."""
    vrs = []
    for port in ports:
        for variable in port.variables:
            if variable.dimensions or variable.type not in ("Real", "Float64"):
                return None
            vrs.append(variable.valueReference)
    return vrs


def _state_vrs(block) -> tuple[list[int], list[int]] | None:
    """(state, derivative) value references, in the FMU's order of states."""
    derivatives = block.fmu.description.derivatives
    states = [d.variable.derivative for d in derivatives]
    if any(s is None or s.dimensions for s in states) or any(d.variable.dimensions
                                                              for d in derivatives):
        return None
    return [s.valueReference for s in states], [d.variable.valueReference for d in derivatives]


def directional_jacobian(block, t: float, x: Sequence[float], u: Sequence[Sequence[float]]
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
    """(A, B, C, D) of a started model-exchange FMU block at (t, x, u) from its directional
    derivatives, or None (see module doc)."""
    if not provides_directional_derivatives(block) or block.instance is None:
        return None
    inputs, outputs = _scalar_vrs(block.input_maps), _scalar_vrs(block.output_maps)
    states = _state_vrs(block)
    if inputs is None or outputs is None or states is None:
        return None
    state_vrs, derivative_vrs = states
    n_x, n_u, n_y = len(state_vrs), len(inputs), len(outputs)
    block.derivatives(FLOAT_MATH, t, list(x), [list(v) for v in u])   # at the point
    slave = block.instance.slave
    unknowns = derivative_vrs + outputs
    J = np.zeros((n_x + n_y, n_x + n_u))
    for column, known in enumerate(state_vrs + inputs):
        try:
            if block.fmu.version == 3:
                values = slave.getDirectionalDerivative(unknowns, [known], [1.0], len(unknowns))
            else:
                values = slave.getDirectionalDerivative(unknowns, [known], [1.0])
        except Exception as error:          # fmpy raises its FMICallException
            raise LinearizationError(f"block '{block.name}': the FMU's directional "
                                     f"derivative failed ({error})") from None
        J[:, column] = np.asarray(values, dtype=float)
    return J[:n_x, :n_x], J[:n_x, n_x:], J[n_x:, :n_x], J[n_x:, n_x:]
