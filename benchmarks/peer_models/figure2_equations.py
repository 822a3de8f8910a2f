"""Figure 2's equations as plain functions, shared by the peer models (SI units).

Law 4 (combination), phi = 0.1, Kd = d0 = 2, Lambda = diag(20, 15), Gamma^-1 = 2.3,
switching sigma (sigma0 = 5, m0 = 1.1), P-hat(0) = (0.8, 1.2); arm (6.1) m1 = m2 = 1 kg,
l = 1 m, g = 9.81; d = 2/(1+t); actuator 100/(s+100). As /work/shared/paper-notes.md.
"""
from __future__ import annotations

import math

import numpy as np

T_END = 20.0          # s
STEP = 1e-3           # s
G = 9.81              # m/s^2
LAM = (20.0, 15.0)    # 1/s
P_HAT0 = (0.8, 1.2)   # kg
CUTOFF = 100.0        # rad/s, actuator 100/(s+100)


def grid() -> np.ndarray:
    """The 1 ms output grid 0..20 s."""
    return np.linspace(0.0, T_END, int(round(T_END / STEP)) + 1)


def disturbance(t: float) -> float:
    """d1 = d2 = 2/(1+t), N.m."""
    return 2.0 / (1.0 + t)


def controller(t: float, x: np.ndarray, p_hat: np.ndarray) -> tuple[list, list]:
    """Torque command (N.m) and Y^T S from arm state x = (q, q') and P-hat at time t."""
    qd = (math.sin(t) + 0.1 * math.sin(3 * t), 0.1 * math.sin(2 * t) + 0.1 * math.sin(4 * t))
    qd1 = (math.cos(t) + 0.3 * math.cos(3 * t), 0.2 * math.cos(2 * t) + 0.4 * math.cos(4 * t))
    qd2 = (-math.sin(t) - 0.9 * math.sin(3 * t), -0.4 * math.sin(2 * t) - 1.6 * math.sin(4 * t))
    q1, q2, w1, w2 = (float(v) for v in x)
    qr1 = [qd1[i] - LAM[i] * ((q1, q2)[i] - qd[i]) for i in range(2)]
    qr2 = [qd2[i] - LAM[i] * ((w1, w2)[i] - qd1[i]) for i in range(2)]
    s = [w1 - qr1[0], w2 - qr1[1]]
    c1, c2, s2, c12 = math.cos(q1), math.cos(q2), math.sin(q2), math.cos(q1 + q2)
    y11 = qr2[0] / 3.0 + 0.5 * G * c1
    y12 = ((4.0 / 3.0 + c2) * qr2[0] + (1.0 / 3.0 + 0.5 * c2) * qr2[1]
           - s2 * w2 * qr1[0] - 0.5 * s2 * w2 * qr1[1] + G * (0.5 * c12 + c1))
    y22 = (1.0 / 3.0 + 0.5 * c2) * qr2[0] + qr2[1] / 3.0 + 0.5 * s2 * w1 * qr1[0] + 0.5 * G * c12
    p1, p2 = float(p_hat[0]), float(p_hat[1])
    sat = [max(-1.0, min(1.0, v / 0.1)) for v in s]
    command = [y11 * p1 + y12 * p2 - 2.0 * s[0] - 2.0 * sat[0],
               y22 * p2 - 2.0 * s[1] - 2.0 * sat[1]]
    return command, [y11 * s[0], y12 * s[0] + y22 * s[1]]


def estimator_rate(p_hat: np.ndarray, yts: np.ndarray) -> list:
    """P-hat' = -Gamma^-1 Y^T S - sigma Gamma^-1 P-hat, kg/s."""
    out = []
    for p, v in zip(p_hat, yts):
        sigma = 5.0 * min(1.0, max(0.0, abs(p) / 1.1 - 1.0))
        out.append(-2.3 * v - sigma * 2.3 * p)
    return out


def arm_rate(x: np.ndarray, tau: np.ndarray, d: float) -> list:
    """(q', q'') of the arm (6.1) under applied torque tau and disturbance d."""
    q1, q2, w1, w2 = (float(v) for v in x)
    c2, s2, c1, c12 = math.cos(q2), math.sin(q2), math.cos(q1), math.cos(q1 + q2)
    d11, d12, d22 = 1.0 / 3.0 + 4.0 / 3.0 + c2, 1.0 / 3.0 + 0.5 * c2, 1.0 / 3.0
    h1 = -s2 * w2 * w1 - 0.5 * s2 * w2 * w2
    h2 = 0.5 * s2 * w1 * w1
    g1 = 0.5 * G * c1 + G * (0.5 * c12 + c1)
    g2 = 0.5 * G * c12
    r1 = float(tau[0]) + d - h1 - g1
    r2 = float(tau[1]) + d - h2 - g2
    det = d11 * d22 - d12 * d12
    return [w1, w2, (d22 * r1 - d12 * r2) / det, (d11 * r2 - d12 * r1) / det]
