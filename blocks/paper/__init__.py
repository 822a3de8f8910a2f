"""The blocks of the paper's application (Chen & Papavassilopoulos 1990): the two-link arm,
its Figure 2 controller, kinematics and the desired trajectories; apart from the general
library so a reader sees which is which."""
from __future__ import annotations

from blocks.paper.arm import TwoLinkArm
from blocks.paper.cartesian import CartesianTrajectory
from blocks.paper.control import AdaptiveLaw, GradientEstimator, ReferenceGenerator, SwitchingTerm
from blocks.paper.kinematics import ForwardKinematics, InverseKinematics
from blocks.paper.trajectories import Disturbance, SinusoidTrajectory

PAPER_BLOCKS = (SinusoidTrajectory, Disturbance, TwoLinkArm, CartesianTrajectory,
                InverseKinematics, ForwardKinematics, ReferenceGenerator, AdaptiveLaw,
                SwitchingTerm, GradientEstimator)

__all__ = ["PAPER_BLOCKS"] + [cls.__name__ for cls in PAPER_BLOCKS]
