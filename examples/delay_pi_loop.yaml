title: A PI loop on a first-order plant with 0.5 s of dead time (a transport delay)
simulation: {t_end: 20.0, step: 0.001}
blocks:
  setpoint: {type: constant, value: [1.0]}
  error: {type: sum, signs: "+-", size: 1}
  # tuned for the dead time: the delay costs 0.5 w rad of phase at w rad/s
  pi: {type: pid, kp: 0.6, ki: 0.5}
  plant: {type: first_order, k: 1.0, tau: 1.0, y0: 0.0}
  # the measurement arrives 0.5 s late; the loop closes through the delay
  sensor: {type: transport_delay, delay: 0.5}        # history_step: the step
connections:
  - [setpoint.y, error.u1]
  - [sensor.y, error.u2]
  - [error.y, pi.u]
  - [pi.y, plant.u]
  - [plant.y, sensor.u]
plots:
  output: {signals: [plant.y, sensor.y], ylabel: "plant output"}
  control: {signals: [pi.y], ylabel: "control"}
