"""Units of ports, and the check that a connection joins compatible ones (with pint).

A port's unit is a string as FMI and Modelica write them (``N.m``, ``rad/s``, ``m/s2``,
``kg.m2``): pint reads them after one rewrite, an exponent written after a unit (``s2``,
``m-1``) becoming ``s**2``. A connection may join

* any port to one whose unit is unknown (``""``) or dimensionless (``rad``, ``1``: pint
  counts radians as dimensionless);
* ports of the same dimension and scale (``N.m`` into ``J``, ``rad/s`` into ``1/s``);
* ports of the same dimension but another scale (``mm`` into ``m``) only through a
  ``scale:`` that converts them (the loader puts a gain of that value in the connection,
  ``conversion`` is the factor it must be);

and never ports of different dimensions (``m`` into ``rad/s``): a ``UnitError``.

pint is imported only when a connection joins two different units (importing it and
reading its definitions costs about 0.6 s of CPU): ``set_units`` stores a unit as written,
and a unit pint cannot read is an error where it is compared, or in ``check_readable``
(``cosim validate``), which reads every unit of the diagram's native blocks.
"""
from __future__ import annotations

import dataclasses
import functools
import re
from typing import Any, Mapping

from cosim.core.cache import cache_root
from cosim.core.errors import DiagramError

#: relative slack when comparing a scale with the conversion factor
SCALE_TOLERANCE = 1e-9

_EXPONENT = re.compile(r"(?<=[A-Za-z])(-?\d+)")


class UnitError(DiagramError):
    """A unit pint does not know, or a connection between incompatible units."""


@functools.lru_cache(maxsize=None)
def _registry():
    """pint's registry, its parsed definitions cached in $COSIM_CACHE/pint (else
    ~/.cache/cosim/compiled/pint): reading them takes most of a second otherwise."""
    import pint

    try:
        return pint.UnitRegistry(cache_folder=cache_root() / "pint")
    except OSError:                      # a cache folder that cannot be written
        return pint.UnitRegistry()
    except Exception:                    # noqa: BLE001 - pint writes its cache in place
        # (flexcache: open, then pickle): a process starting while another writes it
        # reads half a pickle (EOFError, UnpicklingError, ...); the definitions are then
        # read from pint's own files, as without a cache
        return pint.UnitRegistry()


@functools.lru_cache(maxsize=None)
def quantity(unit: str) -> Any:
    """One ``unit`` as a pint Quantity; a UnitError if pint cannot read it."""
    text = _EXPONENT.sub(r"**\1", unit.strip())
    try:
        return _registry().Quantity(1.0, text)
    except Exception as error:           # pint's parse errors have several types
        raise UnitError(f"unit '{unit}' is not a unit pint knows ({type(error).__name__}: "
                        f"{error})") from None


def is_free(unit: str) -> bool:
    """Unknown ("") or dimensionless: connects to anything; a UnitError if pint cannot
    read it."""
    return not unit.strip() or bool(quantity(unit).dimensionless)


def conversion(source: str, target: str) -> float | None:
    """The factor a value in ``source`` units is multiplied by to be in ``target`` units;
    None when either is unknown or dimensionless (nothing is checked); a UnitError when
    the dimensions differ or an offset unit (degC) would need more than a factor."""
    if is_free(source) or is_free(target):
        return None
    a, b = quantity(source), quantity(target)
    if a.dimensionality != b.dimensionality:
        raise UnitError(f"incompatible units: {source} ({a.dimensionality}) into {target} "
                        f"({b.dimensionality})")
    if source.strip() == target.strip():
        return 1.0
    if not (a._is_multiplicative and b._is_multiplicative):
        raise UnitError(f"units {source} and {target} differ by an offset, which a scale "
                        f"cannot convert")
    return float(a.to(b.units).magnitude)


def check_connection(source_unit: str, target_unit: str, where: str) -> None:
    """A connection from a port in ``source_unit`` into one in ``target_unit`` (``where``
    names it): a UnitError unless it is free, equal in dimension and scale (see module
    doc)."""
    try:
        factor = conversion(source_unit, target_unit)
    except UnitError as error:
        raise UnitError(f"{where}: {error.message}") from None
    if factor is not None and abs(factor - 1.0) > SCALE_TOLERANCE:
        raise UnitError(f"{where}: {source_unit} into {target_unit} needs a conversion by "
                        f"{factor:.12g}: give the connection 'scale: {factor:.12g}' (or "
                        f"connect ports of the same unit)")


def check_scale(scale: float, source_unit: str, target_unit: str, where: str) -> None:
    """A connection's ``scale`` converts ``source_unit`` into ``target_unit`` (when both are
    known units): a UnitError if it is not their conversion factor."""
    try:
        factor = conversion(source_unit, target_unit)
    except UnitError as error:
        raise UnitError(f"{where}: {error.message}") from None
    if factor is not None and abs(scale - factor) > SCALE_TOLERANCE * abs(factor):
        raise UnitError(f"{where}: scale {scale:g} does not convert {source_unit} into "
                        f"{target_unit} (that is a factor of {factor:.12g})")


def set_units(block, units: Mapping[str, Any]) -> None:
    """Give ports of ``block`` units (``{port: unit}``, e.g. from a YAML entry's
    ``units:``); a UnitError for an unknown port, a unit pint cannot read, or a port whose
    block already declares another unit."""
    ports = {p.name: (kind, k) for kind in ("input_ports", "output_ports")
             for k, p in enumerate(getattr(block, kind))}
    for name, unit in units.items():
        if name not in ports:
            known = ", ".join(ports) or "none"
            raise UnitError(f"block '{block.name}': units: no port '{name}' (its ports: "
                            f"{known})")
        if not isinstance(unit, str):
            raise UnitError(f"block '{block.name}': units: {name}: expected a unit like "
                            f"'rad/s', got {unit!r}")
        kind, k = ports[name]
        port = getattr(block, kind)[k]
        if port.unit and port.unit != unit:
            raise UnitError(f"block '{block.name}': units: port '{name}' is in {port.unit} "
                            f"(declared by its block type); it cannot be given {unit}")
        getattr(block, kind)[k] = dataclasses.replace(port, unit=unit)


def check_readable(blocks) -> None:
    """Every port unit of the native blocks (not FMUs, whose units are their own) is one
    pint can read: a UnitError naming the block and port if not."""
    for block in blocks:
        if block.self_stepping:
            continue
        for port in block.input_ports + block.output_ports:
            if port.unit.strip():
                try:
                    quantity(port.unit)
                except UnitError as error:
                    raise UnitError(f"block '{block.name}': port '{port.name}': "
                                    f"{error.message}") from None
