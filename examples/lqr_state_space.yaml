title: A MIMO state-space plant under state feedback u = -K x (K from python-control's lqr)
simulation: {t_end: 5.0, step: 0.001}
blocks:
  plant:
    type: state_space
    A: [[0.0, 1.0, 0.0, 0.0], [-2.0, -0.1, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0], [1.0, 0.0, -1.0, -0.1]]
    B: [[0.0, 0.0], [1.0, 0.0], [0.0, 0.0], [0.0, 1.0]]
    C: [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
    x0: [1.0, 0.0, -0.5, 0.0]
  # -K, K = control.lqr(A, B, diag(10, 1, 10, 1), eye(2))[0] to 5 decimals (the test recomputes it)
  feedback: {type: gain, K: [[-1.85106, -2.0554, -0.58851, -0.25764], [-0.58851, -0.25764, -2.43958, -2.31304]]}
connections:
  - [plant.y, feedback.u]
  - [feedback.y, plant.u]
plots:
  states: {signals: [plant.y], ylabel: "state"}
