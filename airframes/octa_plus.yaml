# octa_plus: octorotor in + configuration (PX4 octa_plus).
# Micro indoor design with 5-inch propellers. Motor order and spins follow PX4 (shared/reference/px4_layouts.md).
# Mass: a plausible all-up mass for this class of frame (frame, 3S battery, avionics), not a measured vehicle.
# Inertia: component model of scripts/airframe_inertia.py (central box + arm rods + motor point masses).
name: octa_plus
description: "octorotor in + configuration (PX4 octa_plus)"
mass: 0.9                   # kg
inertia: [5.2020e-03, 5.4045e-03, 1.0463e-02]   # kg m^2 about the COG, principal axes (FLU)
layout: octa_plus
arm_length: 0.18            # m: rotor centre to COG
propulsion:                 # per rotor; 5-inch 2-blade propeller (5030_2)
  b: 9.336e-07              # N s^2: UIUC gwsdd 5.0x3.0 static C_T = 0.1157 (shared/reference/propeller_candidates.csv)
  d: 7.680e-09              # N m s^2: same source, C_P = 0.0471
  omega_max: 2200.0         # rad/s (21 000 rpm): a 2205-class 2600 kV motor on 3S under load
  motor_time_constant: 0.02 # s: first-order lag of w^2, typical of 5-inch ESC + motor
  rotor_inertia: 5.0e-06    # kg m^2: J_TP of a 3 g 5-inch propeller (m D^2 / 12) plus the motor bell
simulation:
  timestep: 0.001           # s
  integrator: rk4           # rk4 | euler | implicitfast
