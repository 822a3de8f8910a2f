# Figure 2 (diagrams/figure2.yaml) with the actuator replaced by the FMU our exporter makes
# of it (fmus/actuator.fmu, FMI 2.0 co-simulation; build it with .venv/bin/python
# fmus/build.py). Everything else is as in figure2.yaml. With coupling: jacobi q(t) equals
# figure2's (1e-9 rad); on the default continuous coupling the FMU is coupled at
# communication points with linear extrapolation, within 2e-4 rad of a tight monolithic
# solve (1e-6 rad after 5 s): tests/system/test_fmu_swap_in.py.
title: "Figure 2 with the actuator as an FMU (co-simulation)"

simulation:
  t_end: 20.0
  step: 0.001
  solver: cosim          # cosim (fixed-step master) | monolithic (scipy reference)
  substeps: 1            # RK4 substeps per communication step

blocks:
  trajectory:            # desired trajectory (6.3)
    type: sinusoid_trajectory
    amplitudes:  [[1.0, 0.1], [0.1, 0.1]]
    frequencies: [[1.0, 3.0], [2.0, 4.0]]
  disturbance:           # d1 = d2 = 2/(1+t)   (6.2)
    type: disturbance
    form: decaying
    amplitude: 2.0
    time_constant: 1.0
  reference:             # qbar, qr', qr'', S   (2.4)-(2.8)
    type: reference
    lam: [20.0, 15.0]
  adaptive_law:          # Y(q, q', qr', qr'') P-hat
    type: adaptive_law
    length: 1.0
    g: 9.81
  damping:               # -Kd S
    type: gain
    k: [-2.0, -2.0]
  vsc:                   # -d0 sat(S/phi)
    type: vsc
    mode: sat
    d0: [2.0, 2.0]
    phi: [0.1, 0.1]
  estimator:             # P-hat' = -Gamma^-1 Y^T S - sigma Gamma^-1 P-hat
    type: estimator
    gamma_inv: [2.3, 2.3]
    p0: [0.8, 1.2]
    sigma: switching
    sigma0: 5.0
    m0: 1.1
  torque:                # commanded torque
    type: sum
    signs: "+++"
    size: 2
    units: {y: N.m}
  actuator:              # unmodelled actuator dynamics 100/(s+100), exported as an FMU
    type: fmu
    path: ../fmus/actuator.fmu     # built by fmus/build.py (cosim export-fmu)
    interface: cs
    inputs:  {u: ["actuator.u[0]", "actuator.u[1]"]}
    outputs: {y: ["actuator.y[0]", "actuator.y[1]"]}
  plant:                 # the arm (6.1), true masses m1 = m2 = 1 kg
    type: two_link_arm
    m1: 1.0
    m2: 1.0
    length: 1.0
    g: 9.81
    q0: [0.0, 0.0]
    qdot0: [0.0, 0.0]

connections:
  - [trajectory.qd,        reference.qd]
  - [trajectory.qd_dot,    reference.qd_dot]
  - [trajectory.qd_ddot,   reference.qd_ddot]
  - [plant.q,              reference.q]
  - [plant.qdot,           reference.qdot]
  - [plant.q,              adaptive_law.q]
  - [plant.qdot,           adaptive_law.qdot]
  - [reference.qr_dot,     adaptive_law.qr_dot]
  - [reference.qr_ddot,    adaptive_law.qr_ddot]
  - [estimator.p_hat,      adaptive_law.p_hat]
  - [adaptive_law.regressor, estimator.regressor]
  - [reference.s,          estimator.s]
  - [reference.s,          damping.u]
  - [reference.s,          vsc.s]
  - [adaptive_law.tau,     torque.u1]
  - [damping.y,            torque.u2]
  - [vsc.tau,              torque.u3]
  - [torque.y,             actuator.u]
  - [actuator.y,           plant.tau]
  - [disturbance.d,        plant.d]

record: [plant.q, plant.qdot, trajectory.qd, reference.qbar, reference.s, estimator.p_hat,
         torque.y, actuator.y]

metrics:
  max_abs_error_after_5s: {signal: reference.qbar, op: max_abs, from: 5.0}
  rms_error:              {signal: reference.qbar, op: rms}
  final_p_hat:            {signal: estimator.p_hat, op: final}

plots:
  tracking:
    signals: [reference.qbar]
    title: "Joint position errors (joint 1 solid, joint 2 dotted)"
    ylabel: "q - qd (rad)"
    labels: ["joint 1", "joint 2"]
  estimates:
    signals: [estimator.p_hat]
    title: "Estimated parameters"
    ylabel: "estimate (kg)"
    labels: ["m1-hat", "m2-hat"]
