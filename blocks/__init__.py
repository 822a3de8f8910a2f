"""The block library. ``LIBRARY`` maps each YAML ``type`` to its block class."""
from __future__ import annotations

from .arm import TwoLinkArm
from .cartesian import CartesianTrajectory
from .control import AdaptiveLaw, GradientEstimator, ReferenceGenerator, SwitchingTerm
from .kinematics import ForwardKinematics, InverseKinematics
from .linear import StateSpace, TransferFunction
from .math_blocks import Demux, Gain, Mux, Polynomial, Sum
from .sources import Constant, Disturbance, SinusoidTrajectory

LIBRARY = {cls.type_name: cls for cls in (
    Constant, SinusoidTrajectory, Disturbance,
    Gain, Sum, Polynomial, Mux, Demux,
    TransferFunction, StateSpace,
    TwoLinkArm,
    CartesianTrajectory, InverseKinematics, ForwardKinematics,
    ReferenceGenerator, AdaptiveLaw, SwitchingTerm, GradientEstimator,
)}

__all__ = ["LIBRARY"] + [cls.__name__ for cls in LIBRARY.values()]
