# a PI controller on the error r - y: the subsystem of pi_loops_subsystem.yaml
blocks:
  error: {type: sum, signs: "+-", size: 1}
  pi: {type: pid, kp: 1.0, ki: 1.0}
connections:
  - [error.y, pi.u]
