# The combination law with the actuator (figure2.yaml), with the task given in Cartesian
# space: the end effector follows a circle, mapped to joint references by the arm's inverse
# kinematics (q_d, q_d' = J^-1 x_d', q_d'' = J^-1 (x_d'' - J' q_d')), which feed the same
# reference generator and law as before. The forward kinematics of the plant's q gives the
# actual end-effector position, and the Cartesian error x - x_d.
#
# Circle: centre (1.0, 0.6) m, radius 0.3 m, 1 rad/s (0.3 m/s). Its distance from the base
# stays in [0.866, 1.466] m (reach: [0, 2] m), so |det J| = |sin q2| >= 0.78 (elbow down):
# far from both singularities (stretched out, r = 2; folded, r = 0). The arm starts at rest
# at q_d(0), the joint angles of the circle's first point (1.3, 0.6) m.
title: "Cartesian circle: combination law, phi = 0.1, with actuator"

simulation:
  t_end: 20.0
  step: 0.001
  solver: cosim
  substeps: 1

blocks:
  path:                  # desired end-effector position x_d(t) and its derivatives
    type: cartesian_trajectory
    shape: circle
    centre: [1.0, 0.6]
    radius: 0.3
    omega: 1.0
    phase: 0.0
  inverse:               # x_d, x_d', x_d'' -> q_d, q_d', q_d''
    type: inverse_kinematics
    l1: 1.0
    l2: 1.0
    elbow: down
    min_det: 0.01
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
  actuator:              # unmodelled actuator dynamics 100/(s+100) per joint
    type: transfer_function
    cutoff: 100.0
    gain: 1.0
    size: 2
  plant:                 # the arm (6.1), true masses m1 = m2 = 1 kg, at rest at q_d(0)
    type: two_link_arm
    m1: 1.0
    m2: 1.0
    length: 1.0
    g: 9.81
    q0: [-0.340489085377230, 1.545793721895535]
    qdot0: [0.0, 0.0]
  hand:                  # the plant's end-effector position
    type: forward_kinematics
    l1: 1.0
    l2: 1.0
  cartesian_error:       # x - x_d (m)
    type: sum
    signs: "+-"
    size: 2

connections:
  - [path.xd,              inverse.xd]
  - [path.xd_dot,          inverse.xd_dot]
  - [path.xd_ddot,         inverse.xd_ddot]
  - [inverse.qd,           reference.qd]
  - [inverse.qd_dot,       reference.qd_dot]
  - [inverse.qd_ddot,      reference.qd_ddot]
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
  - [plant.q,              hand.q]
  - [hand.x,               cartesian_error.u1]
  - [path.xd,              cartesian_error.u2]

record: [path.xd, hand.x, cartesian_error.y, plant.q, inverse.qd, reference.qbar,
         estimator.p_hat, torque.y]

metrics:
  max_abs_cartesian_error_5_20s: {signal: cartesian_error.y, op: max_abs, from: 5.0, to: 20.0}
  rms_cartesian_error_5_20s:     {signal: cartesian_error.y, op: rms, from: 5.0, to: 20.0}
  max_abs_joint_error_5_20s:     {signal: reference.qbar, op: max_abs, from: 5.0, to: 20.0}
  final_p_hat:                   {signal: estimator.p_hat, op: final}

plots:
  path:
    kind: xy
    x: ["path.xd[0]", "hand.x[0]"]
    y: ["path.xd[1]", "hand.x[1]"]
    labels: ["desired", "actual"]
    title: "End-effector path in the plane"
    xlabel: "x (m)"
    ylabel: "y (m)"
  cartesian_error:
    signals: [cartesian_error.y]
    title: "Cartesian error x - x_d (x solid, y dotted)"
    ylabel: "error (m)"
    labels: ["x", "y"]
  tracking:
    signals: [reference.qbar]
    title: "Joint position errors (joint 1 solid, joint 2 dotted)"
    ylabel: "q - qd (rad)"
    labels: ["joint 1", "joint 2"]
