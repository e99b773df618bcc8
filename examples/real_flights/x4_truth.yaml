# yaml-language-server: $schema=../../schemas/airframe.schema.json
# x4_truth: the "real" vehicle of the identification example (docs/real-flights.md, tests/test_identify.py):
# x4_base with b x 1.10, d x 0.85, the inertia's diagonal x (1.15, 1.10, 1.08), motor spin-up 25 ms and
# spin-down 15 ms (the base: 20 ms both ways), and rotor drag k_d (the base has none). Its flight, written
# by mjrotor run --log, is what mjrotor identify is asked to find these values back from.
name: x4_truth
description: "x4_base with known changes: the truth of the identification example"
mass: 0.5
inertia: [1.27535e-03, 1.3519e-03, 2.43281e-03]   # kg m^2: x 1.15, 1.10, 1.08
layout: quad_x
arm_length: 0.1125
propulsion:
  b: 1.02734729e-06         # N s^2: the base's x 1.10
  d: 6.53213153e-09         # N m s^2: the base's x 0.85
  omega_max: 2200.0
  motor_time_constant_up: 0.025    # s
  motor_time_constant_down: 0.015  # s
  rotor_inertia: 5.0e-06
  k_d: 3.0e-05              # N/(m/s)/(rad/s): rotor drag
simulation:
  timestep: 0.001
  integrator: rk4
