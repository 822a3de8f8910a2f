# An ordinary PID loop, the example of docs/analysis.md: a PID controller with a filtered
# derivative, C(s) = Kp + Ki/s + Kd s/(tau s + 1) with Kp = 2, Ki = 1, Kd = 0.5, tau = 0.05,
# written as one transfer function, drives the plant G(s) = 1/(s + 1)^3 in a unit-feedback
# loop (error = r - y). cosim analyze diagrams/pid-loop.yaml --loop-at pid.y gives
# L = C G, its margins and Ms.
title: "PID loop: C(s) = 2 + 1/s + 0.5 s/(0.05 s + 1), G(s) = 1/(s+1)^3"

simulation:
  t_end: 20.0
  step: 0.01

blocks:
  ref:                   # unit step reference
    type: constant
    value: [1.0]
  error:                 # e = r - y
    type: sum
    signs: "+-"
    size: 1
  pid:                   # ((Kd + Kp tau) s^2 + (Kp + Ki tau) s + Ki) / (tau s^2 + s)
    type: transfer_function
    numerator: [0.6, 2.05, 1.0]
    denominator: [0.05, 1.0, 0.0]
  plant:                 # 1 / (s + 1)^3
    type: transfer_function
    numerator: [1.0]
    denominator: [1.0, 3.0, 3.0, 1.0]

connections:
  - [ref.y,   error.u1]
  - [plant.y, error.u2]
  - [error.y, pid.u]
  - [pid.y,   plant.u]
