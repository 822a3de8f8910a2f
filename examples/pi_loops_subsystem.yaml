title: One PI controller subsystem (controller.yaml) reused on two plants
simulation: {t_end: 5.0, step: 0.001}
blocks:
  setpoint: {type: constant, value: [1.0]}
  fast:
    type: subsystem
    diagram: controller.yaml
    inputs: {r: error.u1, y: error.u2}
    outputs: {u: pi.y}
    parameters: {pi.kp: 4.0, pi.ki: 8.0}
  slow:
    type: subsystem
    diagram: controller.yaml
    inputs: {r: error.u1, y: error.u2}
    outputs: {u: pi.y}
    parameters: {pi.kp: 1.0, pi.ki: 0.5}
  plant_fast: {type: first_order, k: 1.0, tau: 0.5}
  plant_slow: {type: second_order, k: 1.0, wn: 2.0, zeta: 0.7}
connections:
  - [setpoint.y, fast.r]
  - [plant_fast.y, fast.y]
  - [fast.u, plant_fast.u]
  - [setpoint.y, slow.r]
  - [plant_slow.y, slow.y]
  - [slow.u, plant_slow.u]
plots:
  outputs: {signals: [plant_fast.y, plant_slow.y], ylabel: "output"}
