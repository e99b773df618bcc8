# yaml-language-server: $schema=../../../schemas/airframe.schema.json
# What sample_px4_events.ulg's parameters do not hold, for a replay of it (tests/test_flightlog_px4.py):
# its rotor geometry, b and d come from the log's CA_ROTOR* parameters (mjrotor replay --geometry log).
# Estimated from the log itself, not from the simulated vehicle's source:
#   mass: the hover (t = 22-26 s): CA_ROTORn_CT sum(u^2) / g = 6.5 x 0.919 / 9.81 = 0.61 kg;
#   omega_max: the ESCs' speed over the command at hover, 629 rad/s (PX4's thrust = CT u^2, w = u w_max).
# Placeholders: the inertia, the layout's arm (replaced by the log's geometry), the motor time constant.
name: sample_px4_events_base
description: "PX4 SITL quadrotor of pyulog's sample log: mass and omega_max estimated from the log"
mass: 0.61                  # kg
inertia: [5.0e-03, 5.0e-03, 9.0e-03]   # kg m^2: placeholder
layout: quad_x
arm_length: 0.25            # m: placeholder (the log's CA_ROTOR* positions replace it)
propulsion:
  b: 1.64e-05               # N s^2: CT / omega_max^2 = 6.5 / 629^2 (the log's parameters replace it)
  d: 8.2e-07                # N m s^2: |KM| b (the log's parameters replace it)
  omega_max: 629.0          # rad/s
  motor_time_constant: 0.05 # s: placeholder
simulation:
  timestep: 0.002
  integrator: rk4
