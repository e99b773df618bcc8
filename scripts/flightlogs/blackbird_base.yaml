# yaml-language-server: $schema=../../schemas/airframe.schema.json
# blackbird_base: the MIT Blackbird quadrotor as far as its flight log tells (the base of
# scripts/blackbird.py: mjrotor identify fits what the log can tell on top of it).
# From the log's README (the Blackbird Dataset, Antonini et al., ISER 2018): mass 0.915 kg, a quad X,
# thrust = C_T * sum(rpm^2) with C_T = 2.03e-8 N/rpm^2 -> b = C_T (60 / 2 pi)^2 = 1.8511e-6 N s^2 per rotor.
# Placeholders, not the vehicle's (a thrust-only log cannot tell them, and the translational replay
# does not use them): arm_length, inertia, d, omega_max, the motor time constant.
name: blackbird_base
description: "MIT Blackbird quadrotor (mass and thrust coefficient from its log; the rest placeholders)"
mass: 0.915                 # kg
inertia: [4.9e-03, 4.9e-03, 6.9e-03]   # kg m^2: placeholder
layout: quad_x
arm_length: 0.16            # m: placeholder
propulsion:
  b: 1.8511e-06             # N s^2: C_T 2.03e-8 N/rpm^2 x (60 / 2 pi)^2
  d: 2.8e-08                # N m s^2: placeholder (d/b ~ 0.015 m, typical of 5-inch propellers)
  omega_max: 2000.0         # rad/s: placeholder (the log's largest thrust needs about 1270 rad/s per rotor)
  motor_time_constant: 0.02 # s: placeholder
simulation:
  timestep: 0.001
  integrator: rk4
