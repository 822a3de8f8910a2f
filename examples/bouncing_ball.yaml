title: A bouncing ball (a block of one's own) stopped after it has fallen for 8 s
library: [ball.py]
simulation: {t_end: 10.0, step: 0.001}
blocks:
  ball: {type: bouncing_ball, g: 9.81, e: 0.8, h0: 10.0}
  clock: {type: clock}
  late: {type: compare, operator: ">=", constant: 8.0}
  halt: {type: stop}
connections:
  - [clock.y, late.u]
  - [late.y, halt.u]
plots:
  height: {signals: [ball.h], ylabel: "height (m)"}
