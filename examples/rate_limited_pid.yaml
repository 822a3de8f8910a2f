title: A rate-limited set point into a PI loop with a saturating actuator and anti-windup
simulation: {t_end: 5.0, step: 0.001}
blocks:
  setpoint: {type: step, time: 0.5, initial: 0.0, final: 1.0}
  # the set point may move by at most 1 unit per second (at the communication points)
  limiter: {type: rate_limiter, rising: 1.0, falling: -1.0}
  error: {type: sum, signs: "+-", size: 1}
  # the actuator saturates at +-1.2; back-calculation (kb) keeps the integral from winding up
  pi: {type: pid, kp: 4.0, ki: 8.0, output_limits: [-1.2, 1.2],
       anti_windup: back_calculation, kb: 4.0}
  # a load of -0.5 from 2.5 s to 4 s: the actuator cannot hold the set point then
  load: {type: pulse, amplitude: -0.5, period: 10.0, duty: 0.15, delay: 2.5}
  drive: {type: sum, signs: "++", size: 1}
  plant: {type: first_order, k: 1.0, tau: 0.5}
connections:
  - [setpoint.y, limiter.u]
  - [limiter.y, error.u1]
  - [plant.y, error.u2]
  - [error.y, pi.u]
  - [pi.y, drive.u1]
  - [load.y, drive.u2]
  - [drive.y, plant.u]
plots:
  tracking: {signals: [setpoint.y, limiter.y, plant.y], ylabel: "set point, output"}
  actuator: {signals: [pi.y], ylabel: "actuator (limited to +-1.2)"}
