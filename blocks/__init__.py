"""The block library. ``LIBRARY`` maps each YAML ``type`` to its block class.

The general library is one module per category (``sources``, ``math_blocks``, ``linear``
and ``continuous``, ``discrete``, ``nonlinear``, ``sinks``); the paper's application is
``blocks.paper``. ``CATEGORIES`` lists the general library's classes by category (the
reference page docs/library.md is generated from it).
"""
from __future__ import annotations

from cosim.core.scaling import register_scale_block

from blocks.continuous import Derivative, FirstOrder, Pid, SecondOrder, ZeroPoleGain
from blocks.delay import TransportDelay
from blocks.discrete import (
    DiscreteIntegrator,
    DiscreteStateSpace,
    DiscreteTransferFunction,
    UnitDelay,
    ZeroOrderHold,
)
from blocks.discrete_pid import DiscretePid
from blocks.functions import Expression, Function, MinMax, Product
from blocks.integrator import Integrator
from blocks.linear import StateSpace, TransferFunction
from blocks.lookup import LookupTable, LookupTable2D
from blocks.math_blocks import Demux, Gain, Mux, Polynomial, Selector, Sum
from blocks.memory import Backlash, RateLimiter
from blocks.nonlinear import Compare, DeadZone, Logic, Quantizer, Relay, Saturation, Switch
from blocks.paper import (
    PAPER_BLOCKS,
    AdaptiveLaw,
    CartesianTrajectory,
    Disturbance,
    ForwardKinematics,
    GradientEstimator,
    InverseKinematics,
    ReferenceGenerator,
    SinusoidTrajectory,
    SwitchingTerm,
    TwoLinkArm,
)
from blocks.sinks import Stop
from blocks.sources import Chirp, Clock, Constant, Ramp, Sine
from blocks.timed_sources import Pulse, Step, Table, WhiteNoise

#: the general library's block classes by category, in the order of docs/library.md
CATEGORIES: dict[str, tuple[type, ...]] = {
    "sources": (Constant, Step, Ramp, Sine, Pulse, Chirp, Clock, WhiteNoise, Table),
    "math": (Gain, Sum, Product, Polynomial, Function, MinMax, Selector, Expression, Mux,
             Demux),
    "continuous": (Integrator, TransferFunction, StateSpace, FirstOrder, SecondOrder,
                   Derivative, ZeroPoleGain, Pid, TransportDelay),
    "discrete": (UnitDelay, ZeroOrderHold, DiscreteTransferFunction, DiscreteStateSpace,
                 DiscreteIntegrator, DiscretePid),
    "nonlinear": (Saturation, DeadZone, Relay, Quantizer, Switch, Compare, Logic,
                  RateLimiter, Backlash, LookupTable, LookupTable2D),
    "sinks": (Stop,),
}

LIBRARY = {cls.type_name: cls for group in (*CATEGORIES.values(), PAPER_BLOCKS)
           for cls in group}

# a scaled connection (Diagram.connect(..., scale=k), YAML's scale:) is this gain
register_scale_block(lambda name, k: Gain(name, k=k))

__all__ = ["LIBRARY", "CATEGORIES", "PAPER_BLOCKS"] + [cls.__name__ for cls in LIBRARY.values()]
