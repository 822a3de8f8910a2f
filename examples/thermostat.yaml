title: A thermostat - a relay with hysteresis heating a room
simulation: {t_end: 5.0, step: 0.001}
blocks:
  # T' = 10 + 15 q - T (degC, s); the relay heats (q = 1) until 21 degC, then waits for 19
  sensor: {type: gain, k: -1.0}
  relay: {type: relay, on_threshold: -19.0, off_threshold: -21.0, initial: on}
  heater: {type: gain, k: 15.0}
  ambient: {type: constant, value: [10.0]}
  inflow: {type: sum, signs: "++", size: 1}
  room: {type: first_order, k: 1.0, tau: 1.0, y0: 15.0}
connections:
  - [room.y, sensor.u]
  - [sensor.y, relay.u]
  - [relay.y, heater.u]
  - [heater.y, inflow.u1]
  - [ambient.y, inflow.u2]
  - [inflow.y, room.u]
plots:
  room: {signals: [room.y], ylabel: "temperature (degC)"}
