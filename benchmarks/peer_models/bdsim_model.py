"""Figure 2 in bdsim: FUNCTION blocks for the controller and the rates, INTEGRATORs for the
arm and the estimator, LTI_SS for the actuator; integrated by scipy's solve_ivp through
bdsim (bdsim has no fixed-step RK4: RK45 with max_step 1 ms is its nearest equivalent)."""
from __future__ import annotations

import importlib.util

import numpy as np

from . import figure2_equations as eq


def available() -> bool:
    return importlib.util.find_spec("bdsim") is not None


def _control_ports(t, x, p_hat):
    """Torque commands of joint 1 and 2 (scalar ports) and Y^T S."""
    command, yts = eq.controller(t, x, p_hat)
    return command[0], command[1], np.array(yts)


def simulate(max_step: float = eq.STEP) -> tuple[np.ndarray, np.ndarray]:
    """Run the loop in bdsim (RK45, steps of at most ``max_step`` s); (t, q)."""
    import bdsim

    sim = bdsim.BDSim(animation=False, graphics=False, progress=False)
    bd = sim.blockdiagram()
    clock = bd.TIME()
    arm = bd.INTEGRATOR(x0=[0.0, 0.0, 0.0, 0.0])
    estimator = bd.INTEGRATOR(x0=list(eq.P_HAT0))
    actuators = [bd.LTI_SISO(eq.CUTOFF, [1.0, eq.CUTOFF]) for _ in range(2)]
    control = bd.FUNCTION(_control_ports, nin=3, nout=3)
    arm_rate = bd.FUNCTION(
        lambda x, tau1, tau2, t: np.array(eq.arm_rate(x, (tau1, tau2), eq.disturbance(t))),
        nin=4)
    estimator_rate = bd.FUNCTION(lambda p, yts: np.array(eq.estimator_rate(p, yts)), nin=2)
    bd.connect(clock, control[0], arm_rate[3])
    bd.connect(arm, control[1], arm_rate[0])
    bd.connect(estimator, control[2], estimator_rate[0])
    for joint, actuator in enumerate(actuators):
        bd.connect(control[joint], actuator)
        bd.connect(actuator, arm_rate[1 + joint])
    bd.connect(control[2], estimator_rate[1])
    bd.connect(arm_rate, arm)
    bd.connect(estimator_rate, estimator)
    bd.compile()
    out = sim.run(bd, T=eq.T_END, dt=eq.STEP, max_step=max_step, solver="RK45", watch=[arm])
    t = np.asarray(out.t)
    x = np.asarray(out.x)
    return t, x[:, :2] if x.shape[0] == t.size else x[:2].T
