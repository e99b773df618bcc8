# yaml-language-server: $schema=../schemas/airframe.schema.json
# hex_tilted: a hexarotor whose rotors are tilted +-20 deg alternately about their arms.
# The non-flat contrast the paper draws: tilted thrust axes make Gamma_B full rank (6), so the
# vehicle can produce lateral force and all torques independently (fully actuated).
# Geometry, motor order and spins as h6 (PX4 hex_x); angle_deg is the azimuth counter-clockwise
# from the nose (FLU, chi_i of eq. 12). tilt_deg rotates a rotor's axis about its own arm.
# Mass and propulsion as h6 plus 0.02 kg of tilted motor mounts; inertia from scripts/airframe_inertia.py.
# Aerodynamics (k_d, k_z, drag): estimated, not measured (mjrotor.model.aerodynamics, docs/physics.md):
#   rotor drag and induced inflow by blade-element momentum theory from the propeller's C_T, C_P, pitch
#   and diameter; body drag from the drawn frame's projected areas x C_D 1.1. `mjrotor analyze hex_tilted --aero`.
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
  propeller: "5030_2"       # assets/propellers.yaml: UIUC gwsdd 5.0x3.0, C_T 0.1157, C_P 0.0471
                            #   -> b 9.3395e-07 N s^2 (eq. 13), d 7.6849e-09 N m s^2 (eq. 14)
  omega_max: 2200.0         # rad/s (21 000 rpm): a 2205-class 2600 kV motor on 3S under load
  motor_time_constant: 0.02 # s: first-order motor lag (of w; motor_model omega2 lags w^2 as the paper does), typical of 5-inch ESC + motor
  rotor_inertia: 5.0e-06    # kg m^2: J_TP of a 3 g 5-inch propeller (m D^2 / 12) plus the motor bell
  k_d: 4.86e-06             # N/(m/s)/(rad/s): rotor drag (H-force), rigid-blade BEMT of the 5030_2
  k_z: 5.98e-05             # N/(m/s)/(rad/s): induced inflow, the 5030_2's BEMT gust response
drag:                       # parasitic drag of the frame as drawn: 1/2 rho C_D A, C_D 1.1 (Hoerner)
  c_Dx: 0.00684             # N/(m/s)^2; A 102 cm^2 seen from the front
  c_Dy: 0.00651             # A 96.7 cm^2 from the side
  c_Dz: 0.0107              # A 159 cm^2 from above
power:                      # motor x ESC 0.6-0.7, as measured on 5-inch thrust stands
  motor_efficiency: 0.75    # shaft power / motor electrical power
  esc_efficiency: 0.90      # motor power / ESC input power (product 0.675)
  avionics_power: 3.0       # W: flight controller, indoor sensors, radio (typically 1-5 W)
battery:                    # 3S LiPo sized by a stated rule, not a measured pack: about 25 % of the
                            #   all-up mass at 0.085 kg per Ah (0.72 kg -> 2100 mAh)
  cells: 3
  capacity_mah: 2100
  usable_fraction: 0.8      # land with 20 % left (the usual margin)
  cell_resistance: 0.0071   # ohm per cell: 0.015 ohm Ah / capacity, typical of new LiPo packs
  cutoff_cell_voltage: 3.3  # V per cell under load
  nominal_cell_voltage: 3.7 # V per cell: omega_max above holds at the nominal 11.1 V
  peukert_exponent: 1.0     # 1.0-1.1 is usual and matters little at 3-5 C
simulation:
  timestep: 0.001           # s
  integrator: rk4           # rk4 | euler | implicitfast
