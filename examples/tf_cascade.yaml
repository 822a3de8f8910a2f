title: A cascade of transfer functions driven by a chirp
simulation: {t_end: 5.0, step: 0.001}
blocks:
  u: {type: chirp, amplitude: 1.0, f0: 0.1, f1: 2.0, t1: 5.0}
  lead: {type: transfer_function, numerator: [0.5, 1.0], denominator: [0.05, 1.0]}
  plant: {type: zero_pole_gain, poles: ["-1+3j", "-1-3j"], gain: 10.0}
  sensor: {type: first_order, k: 1.0, tau: 0.02}
connections:
  - [u.y, lead.u]
  - [lead.y, plant.u]
  - [plant.y, sensor.u]
plots:
  cascade: {signals: [u.y, sensor.y], ylabel: "signal"}
