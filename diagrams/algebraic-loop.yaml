# A plant whose feedback goes through a static nonlinear algebraic loop: the controller's
# signal z solves z = x - z^3 (z + z^3 = x) at every evaluation, and the plant integrates
# dx/dt = -z from x(0) = 2. The loop is solved by Newton iteration
# (simulation.algebraic_loops: solve; docs/algebraic-loops.md). With x = z + z^3,
# (1 + 3 z^2) dz/dt = -z, so the exact solution keeps ln z + 1.5 z^2 + t = 1.5.
title: "Algebraic loop: dx/dt = -z, z + z^3 = x"

simulation:
  t_end: 2.0
  step: 0.01
  algebraic_loops: solve

blocks:
  plant:                 # dx/dt = -z, y = x
    type: state_space
    A: [[0.0]]
    B: [[-1.0]]
    C: [[1.0]]
    x0: [2.0]
  z:                     # z = x - z^3
    type: sum
    signs: "+-"
    size: 1
  cube:                  # z^3
    type: polynomial
    coefficients: [0.0, 0.0, 0.0, 1.0]

connections:
  - [plant.y, z.u1]
  - [cube.y, z.u2]
  - [z.y, cube.u]
  - [z.y, plant.u]

metrics:
  final_z: {signal: z.y, op: final}
