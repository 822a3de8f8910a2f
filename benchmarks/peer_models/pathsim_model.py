"""Figure 2 in PathSim: a Function block for the controller, ODE blocks for the arm and the
estimator, two TransferFunctionNumDen blocks for the actuator, a Scope on q; PathSim's own
fixed-step RK4 at 1 ms (all blocks integrated together; no Jacobi hold)."""
from __future__ import annotations

import importlib.util

import numpy as np

from . import figure2_equations as eq


def available() -> bool:
    return importlib.util.find_spec("pathsim") is not None


def _control(t, q1, q2, w1, w2, p1, p2):
    command, yts = eq.controller(t, (q1, q2, w1, w2), (p1, p2))
    return command[0], command[1], yts[0], yts[1]


def simulate() -> tuple[np.ndarray, np.ndarray]:
    from pathsim import Connection, Simulation
    from pathsim.blocks import ODE, Function, Scope, Source, TransferFunctionNumDen
    from pathsim.solvers import RK4

    clock = Source(lambda t: t)
    arm = ODE(lambda x, u, t: np.array(eq.arm_rate(x, u, eq.disturbance(t))),
              initial_value=np.zeros(4))
    estimator = ODE(lambda x, u, t: np.array(eq.estimator_rate(x, u)),
                    initial_value=np.array(eq.P_HAT0))
    actuators = [TransferFunctionNumDen(Num=[eq.CUTOFF], Den=[1.0, eq.CUTOFF]) for _ in range(2)]
    control = Function(_control)
    scope = Scope()
    connections = [Connection(clock, control[0])]
    connections += [Connection(arm[i], control[1 + i]) for i in range(4)]
    connections += [Connection(estimator[i], control[5 + i]) for i in range(2)]
    connections += [Connection(control[i], actuators[i]) for i in range(2)]
    connections += [Connection(actuators[i], arm[i]) for i in range(2)]
    connections += [Connection(control[2 + i], estimator[i]) for i in range(2)]
    connections += [Connection(arm[0], scope[0]), Connection(arm[1], scope[1])]
    blocks = [clock, arm, estimator, *actuators, control, scope]
    sim = Simulation(blocks, connections, dt=eq.STEP, Solver=RK4, log=False)
    sim.run(eq.T_END)
    t, data = scope.read()
    return np.asarray(t), np.asarray(data).T
