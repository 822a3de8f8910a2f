title: PID speed control of a DC motor with a saturating drive and anti-windup
simulation: {t_end: 2.0, step: 0.001}
blocks:
  setpoint: {type: constant, value: [1.0]}
  error: {type: sum, signs: "+-", size: 1}
  # the drive saturates at +-12 V; back-calculation keeps the integral from winding up
  pid: {type: pid, kp: 20.0, ki: 60.0, kd: 0.0, output_limits: [-12.0, 12.0],
        anti_windup: back_calculation, kb: 5.0}
  # speed w (rad/s) of the motor from the voltage: K / ((J s + b)(L s + R) + K^2)
  motor: {type: transfer_function, numerator: [0.01],
          denominator: [0.005, 0.06, 0.1001]}
connections:
  - [setpoint.y, error.u1]
  - [motor.y, error.u2]
  - [error.y, pid.u]
  - [pid.y, motor.u]
plots:
  speed: {signals: [motor.y], ylabel: "speed (rad/s)"}
  voltage: {signals: [pid.y], ylabel: "voltage (V)"}
