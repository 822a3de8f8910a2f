title: Quarter-car suspension over a 10 cm curb, with a bump stop (dead zone)
simulation: {t_end: 2.0, step: 0.001}
blocks:
  # the road rises by 10 cm at t = 0.5 s (a curb): a time event
  road: {type: step, time: 0.5, initial: 0.0, final: 0.1}
  # x = [body height zs, body speed, wheel height zu, wheel speed]; u = [road, bump force]
  # body 250 kg, wheel 40 kg, spring 16 kN/m, damper 1 kN.s/m, tyre 160 kN/m
  car:
    type: state_space
    A: [[0.0, 1.0, 0.0, 0.0], [-64.0, -4.0, 64.0, 4.0],
        [0.0, 0.0, 0.0, 1.0], [400.0, 25.0, -4400.0, -25.0]]
    B: [[0.0, 0.0], [0.0, -0.004], [0.0, 0.0], [4000.0, 0.025]]
    C: [[1.0, 0.0, -1.0, 0.0], [1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]]
  # the bump stop: free within +-3 cm of suspension travel (zs - zu), then 80 kN/m
  play: {type: dead_zone, start: -0.03, end: 0.03}
  stop_spring: {type: gain, k: 80000.0}
  inputs: {type: mux, sizes: [1, 1]}
connections:
  - [road.y, inputs.u1]
  - [stop_spring.y, inputs.u2]
  - [inputs.y, car.u]
  - ["car.y[0]", play.u]
  - [play.y, stop_spring.u]
plots:
  heights: {signals: ["car.y[1:3]"], ylabel: "body, wheel height (m)"}
  travel: {signals: ["car.y[0]"], ylabel: "suspension travel zs - zu (m)"}
  bump_force: {signals: [stop_spring.y], ylabel: "bump-stop force (N)"}
