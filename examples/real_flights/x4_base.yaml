# yaml-language-server: $schema=../../schemas/airframe.schema.json
# x4_base: the base of the identification example (docs/real-flights.md): the shipped x4 without its
# battery and power sections (so that no voltage sag caps omega_max in the flights).
name: x4_base
description: "x4 (PX4 quad_x, 225 mm), no battery: the base an identification starts from"
mass: 0.5                   # kg
inertia: [1.1090e-03, 1.2290e-03, 2.2526e-03]   # kg m^2
layout: quad_x
arm_length: 0.1125          # m
propulsion:
  propeller: "5030_2"       # b 9.3395e-07 N s^2, d 7.6849e-09 N m s^2 (assets/propellers.yaml)
  omega_max: 2200.0         # rad/s
  motor_time_constant: 0.02 # s
  rotor_inertia: 5.0e-06    # kg m^2
simulation:
  timestep: 0.001
  integrator: rk4
