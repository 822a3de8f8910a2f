"""A block's ports as FMU get/set calls: one pre-allocated buffer per FMI type, made once.

``PortValues(instance, ports)`` flattens the ports' elements (port order, an array's
elements in order) and groups them by FMI type. When every element is Float64/Real (the
usual case) ``set``/``get`` are the adapter's ``float_io`` calls on one ``RealBuffer``,
exactly as before typed variables existed; otherwise one ``TypedBuffer`` per type, each
value converted at the boundary (``cosim.fmi.importer.values``). ``select`` keeps only
some variables (the model-exchange block splits continuous from discrete inputs); the
positions still index the ports' full flat vector.
"""
from __future__ import annotations

from functools import partial
from typing import Callable, Sequence

from fmpy.model_description import ModelVariable

from cosim.fmi.importer.description import PortMap
from cosim.fmi.importer.values import FLOAT_TYPES, TypedBuffer, from_fmu


def is_discrete(variable: ModelVariable) -> bool:
    """Set only in initialization, event mode and (CS) at communication points: variability
    discrete/tunable, or any non-float type (FMI 2 Integer/Boolean are always discrete)."""
    return variable.variability in ("discrete", "tunable") or variable.type not in FLOAT_TYPES


class PortValues:
    """Set or get the values of some ports' FMU variables; ``set(values)`` takes the ports'
    full flat vector, ``get()`` returns it (unselected positions 0.0)."""

    def __init__(self, instance, ports: Sequence[PortMap],
                 select: Callable[[ModelVariable], bool] | None = None):
        elements = [e for port in ports for e in port.elements()]
        self.size = len(elements)
        groups: dict[str, list[int]] = {}
        for position, (variable, _) in enumerate(elements):
            if select is None or select(variable):
                groups.setdefault(variable.type, []).append(position)
        self.positions = sorted(p for group in groups.values() for p in group)
        self.empty = not self.positions
        version = instance.fmu.version
        kinds = set(groups)
        if kinds <= {"Real", "Float64"} and self.positions == list(range(self.size)):
            from cosim.fmi.importer.instance import RealBuffer
            low_set, low_get = instance.real_io()
            buffer = RealBuffer(_vrs(elements, self.positions), self.size)
            self.set = partial(low_set, buffer)          # the all-Float64 path: unchanged
            self.get = partial(low_get, buffer)
            self.real_buffer: RealBuffer | None = buffer   # the compiled loop's, too
            return
        self.real_buffer = None
        self._groups = []
        for kind, positions in groups.items():
            buffer = TypedBuffer(kind, version, _vrs(elements, positions),
                                 [elements[p][1] for p in positions])
            low_set, low_get = instance.calls.typed_io(instance.slave, kind)
            self._groups.append((positions, buffer, low_set, low_get))
        self.set, self.get = self._set_typed, self._get_typed

    def _set_typed(self, values: Sequence[float]) -> None:
        """Convert and set (``ConversionError`` names the variable)."""
        for positions, buffer, low_set, _ in self._groups:
            low_set(buffer, buffer.convert([values[p] for p in positions]))

    def _get_typed(self) -> list[float]:
        flat = [0.0] * self.size
        for positions, buffer, _, low_get in self._groups:
            for p, v in zip(positions, from_fmu(low_get(buffer), buffer.kind)):
                flat[p] = v
        return flat

    def pick(self, values: Sequence[float]) -> list[float]:
        """The selected positions of a full flat vector (to see whether they changed)."""
        return [values[p] for p in self.positions]


def _vrs(elements: list[tuple[ModelVariable, str]], positions: list[int]) -> list[int]:
    """One value reference per variable (an array's elements share it), in order."""
    vrs: list[int] = []
    last = None
    for p in positions:
        variable = elements[p][0]
        if variable is not last:
            vrs.append(variable.valueReference)
            last = variable
    return vrs
