"""Figure 2 in python-control: nonlinear I/O systems (arm, estimator, static controller) and
a linear state-space actuator, joined by ``interconnect`` and run by
``input_output_response``, which integrates with scipy's solve_ivp (no fixed-step RK4:
RK45 with max_step 1 ms is its nearest equivalent)."""
from __future__ import annotations

import importlib.util

import numpy as np

from . import figure2_equations as eq


def available() -> bool:
    return importlib.util.find_spec("control") is not None


def simulate() -> tuple[np.ndarray, np.ndarray]:
    import control as ct

    arm = ct.nlsys(lambda t, x, u, params: eq.arm_rate(x, u, eq.disturbance(t)),
                   lambda t, x, u, params: x, name="arm", states=4,
                   inputs=["tau1", "tau2"], outputs=["q1", "q2", "w1", "w2"])
    estimator = ct.nlsys(lambda t, x, u, params: eq.estimator_rate(x, u),
                         lambda t, x, u, params: x, name="estimator", states=2,
                         inputs=["yts1", "yts2"], outputs=["p1", "p2"])
    control = ct.nlsys(None, lambda t, x, u, params: np.concatenate(eq.controller(t, u[:4], u[4:])),
                       name="control", inputs=["q1", "q2", "w1", "w2", "p1", "p2"],
                       outputs=["c1", "c2", "yts1", "yts2"])
    actuator = ct.ss(-eq.CUTOFF * np.eye(2), eq.CUTOFF * np.eye(2), np.eye(2), np.zeros((2, 2)),
                     name="actuator", inputs=["c1", "c2"], outputs=["tau1", "tau2"])
    loop = ct.interconnect([arm, estimator, control, actuator], inputs=[], outputs=["q1", "q2"])
    t = eq.grid()
    x0 = _initial_state(loop)
    response = ct.input_output_response(loop, t, 0.0, x0, t_eval=t, solve_ivp_method="RK45",
                                        solve_ivp_kwargs={"max_step": eq.STEP})
    return np.asarray(response.time), np.asarray(response.outputs).T


def _initial_state(loop) -> np.ndarray:
    """Arm and actuator at rest, P-hat(0) = (0.8, 1.2), in the interconnection's state order."""
    x0 = np.zeros(loop.nstates)
    for value, name in zip(eq.P_HAT0, ("estimator_x[0]", "estimator_x[1]")):
        x0[loop.state_labels.index(name)] = value
    return x0
