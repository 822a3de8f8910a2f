title: Lotka-Volterra predator and prey, written with expression blocks
simulation: {t_end: 20.0, step: 0.001}
blocks:
  prey_rate: {type: expression, expression: "a*prey - b*prey*predator",
              inputs: [prey, predator], parameters: {a: 1.1, b: 0.4}}
  predator_rate: {type: expression, expression: "d*prey*predator - c*predator",
                  inputs: [prey, predator], parameters: {c: 0.4, d: 0.1}}
  prey: {type: integrator, x0: 10.0}
  predator: {type: integrator, x0: 10.0}
connections:
  - [prey.y, prey_rate.prey]
  - [predator.y, prey_rate.predator]
  - [prey.y, predator_rate.prey]
  - [predator.y, predator_rate.predator]
  - [prey_rate.y, prey.u]
  - [predator_rate.y, predator.u]
plots:
  populations: {signals: [prey.y, predator.y], ylabel: "population"}
