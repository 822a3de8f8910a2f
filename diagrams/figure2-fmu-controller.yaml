# Figure 2 (diagrams/figure2.yaml) with the controller - the reference, adaptive_law, vsc
# and estimator blocks - replaced by the one FMU our exporter makes of that group
# (fmus/controller.fmu, FMI 2.0 co-simulation; build it with .venv/bin/python fmus/build.py).
# The trajectory, disturbance, damping, torque sum, actuator and plant are as in
# figure2.yaml; record, metrics and plots name the controller's ports instead of the
# blocks it replaces. q(t) is compared with figure2.yaml in tests/system/test_fmu_swap_in.py.
title: "Figure 2 with the controller as one FMU (co-simulation)"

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
  controller:            # reference, adaptive_law, vsc and estimator of figure2.yaml, exported
    type: fmu              # as one FMU (built by fmus/build.py: cosim export-fmu)
    path: ../fmus/controller.fmu
    interface: cs
    inputs:
      q:       ["reference.q[0]", "reference.q[1]"]
      qdot:    ["reference.qdot[0]", "reference.qdot[1]"]
      qd:      ["reference.qd[0]", "reference.qd[1]"]
      qd_dot:  ["reference.qd_dot[0]", "reference.qd_dot[1]"]
      qd_ddot: ["reference.qd_ddot[0]", "reference.qd_ddot[1]"]
      q_law:   ["adaptive_law.q[0]", "adaptive_law.q[1]"]
      qdot_law: ["adaptive_law.qdot[0]", "adaptive_law.qdot[1]"]
    outputs:
      qbar:    ["reference.qbar[0]", "reference.qbar[1]"]
      s:       ["reference.s[0]", "reference.s[1]"]
      p_hat:   ["estimator.p_hat[0]", "estimator.p_hat[1]"]
      tau_law: ["adaptive_law.tau[0]", "adaptive_law.tau[1]"]
      tau_vsc: ["vsc.tau[0]", "vsc.tau[1]"]
    parameters:            # the values of figure2.yaml
      "reference.lam[0]": 20.0
      "reference.lam[1]": 15.0
      adaptive_law.length: 1.0
      adaptive_law.g: 9.81
      "vsc.d0[0]": 2.0
      "vsc.d0[1]": 2.0
      "vsc.phi[0]": 0.1
      "vsc.phi[1]": 0.1
      "estimator.gamma_inv[0]": 2.3
      "estimator.gamma_inv[1]": 2.3
      "estimator.p0[0]": 0.8
      "estimator.p0[1]": 1.2
      estimator.sigma0: 5.0
      estimator.m0: 1.1
  damping:               # -Kd S
    type: gain
    k: [-2.0, -2.0]
  torque:                # commanded torque
    type: sum
    signs: "+++"
    size: 2
    units: {y: N.m}
  actuator:              # unmodelled actuator dynamics 100/(s+100) per joint
    type: transfer_function
    cutoff: 100.0
    gain: 1.0
    size: 2
  plant:                 # the arm (6.1), true masses m1 = m2 = 1 kg
    type: two_link_arm
    m1: 1.0
    m2: 1.0
    length: 1.0
    g: 9.81
    q0: [0.0, 0.0]
    qdot0: [0.0, 0.0]

connections:
  - [trajectory.qd,        controller.qd]
  - [trajectory.qd_dot,    controller.qd_dot]
  - [trajectory.qd_ddot,   controller.qd_ddot]
  - [plant.q,              controller.q]
  - [plant.qdot,           controller.qdot]
  - [plant.q,              controller.q_law]
  - [plant.qdot,           controller.qdot_law]
  - [controller.s,         damping.u]
  - [controller.tau_law,   torque.u1]
  - [damping.y,            torque.u2]
  - [controller.tau_vsc,   torque.u3]
  - [torque.y,             actuator.u]
  - [actuator.y,           plant.tau]
  - [disturbance.d,        plant.d]

record: [plant.q, plant.qdot, trajectory.qd, controller.qbar, controller.s, controller.p_hat,
         torque.y, actuator.y]

metrics:
  max_abs_error_after_5s: {signal: controller.qbar, op: max_abs, from: 5.0}
  rms_error:              {signal: controller.qbar, op: rms}
  final_p_hat:            {signal: controller.p_hat, op: final}

plots:
  tracking:
    signals: [controller.qbar]
    title: "Joint position errors (joint 1 solid, joint 2 dotted)"
    ylabel: "q - qd (rad)"
    labels: ["joint 1", "joint 2"]
  estimates:
    signals: [controller.p_hat]
    title: "Estimated parameters"
    ylabel: "estimate (kg)"
    labels: ["m1-hat", "m2-hat"]
