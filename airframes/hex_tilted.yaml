# hex_tilted: a hexarotor whose rotors are tilted +-20 deg alternately about their arms.
# The non-flat contrast the paper draws: tilted thrust axes make Gamma_B full rank (6), so the
# vehicle can produce lateral force and all torques independently (fully actuated).
# Geometry, motor order and spins as h6 (PX4 hex_x); angle_deg is the azimuth counter-clockwise
# from the nose (FLU, chi_i of eq. 12). tilt_deg rotates a rotor's axis about its own arm.
# Mass and propulsion as h6 plus 0.02 kg of tilted motor mounts; inertia from scripts/airframe_inertia.py.
name: hex_tilted
description: "hexarotor with rotors tilted +-20 deg alternately about their arms (fully actuated)"
mass: 0.72                 # kg
inertia: [2.4490e-03, 2.6178e-03, 4.9468e-03]   # kg m^2
rotors:
  - {name: rotor1, angle_deg: -90.0, arm: 0.14, spin: cw, tilt_deg: 20.0}
  - {name: rotor2, angle_deg: 90.0, arm: 0.14, spin: ccw, tilt_deg: -20.0}
  - {name: rotor3, angle_deg: 30.0, arm: 0.14, spin: cw, tilt_deg: 20.0}
  - {name: rotor4, angle_deg: -150.0, arm: 0.14, spin: ccw, tilt_deg: -20.0}
  - {name: rotor5, angle_deg: -30.0, arm: 0.14, spin: ccw, tilt_deg: -20.0}
  - {name: rotor6, angle_deg: 150.0, arm: 0.14, spin: cw, tilt_deg: 20.0}
propulsion:                 # per rotor; 5-inch 2-blade propeller (5030_2)
  b: 9.336e-07              # N s^2: UIUC gwsdd 5.0x3.0 static C_T = 0.1157 (shared/reference/propeller_candidates.csv)
  d: 7.680e-09              # N m s^2: same source, C_P = 0.0471
  omega_max: 2200.0         # rad/s (21 000 rpm): a 2205-class 2600 kV motor on 3S under load
  motor_time_constant: 0.02 # s: first-order lag of w^2, typical of 5-inch ESC + motor
  rotor_inertia: 5.0e-06    # kg m^2: J_TP of a 3 g 5-inch propeller (m D^2 / 12) plus the motor bell
simulation:
  timestep: 0.001           # s
  integrator: rk4           # rk4 | euler | implicitfast
