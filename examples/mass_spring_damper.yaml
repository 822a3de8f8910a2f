title: A mass-spring-damper driven by a force table from a CSV file
simulation: {t_end: 5.0, step: 0.001}
blocks:
  force: {type: table, file: force.csv, columns: [force], interpolation: previous}
  # m x'' + c x' + k x = F with m = 1 kg, c = 0.4 N.s/m, k = 4 N/m
  plant: {type: state_space, A: [[0.0, 1.0], [-4.0, -0.4]], B: [[0.0], [1.0]],
          C: [[1.0, 0.0]]}
connections:
  - [force.y, plant.u]
plots:
  position: {signals: [plant.y, force.y], ylabel: "m, N"}
