title: A discrete PI controller (20 ms) on a continuous first-order plant (1 ms steps)
simulation: {t_end: 1.0, step: 0.001}
blocks:
  setpoint: {type: step, time: 0.0, final: 1.0}
  error: {type: sum, signs: "+-", size: 1}
  controller: {type: discrete_pid, kp: 2.0, ki: 5.0, sample_time: 0.02}
  plant: {type: first_order, k: 1.0, tau: 0.3}
connections:
  - [setpoint.y, error.u1]
  - [plant.y, error.u2]
  - [error.y, controller.u]
  - [controller.y, plant.u]
plots:
  response: {signals: [plant.y, controller.y], ylabel: "signal"}
