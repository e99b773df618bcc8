# yaml-language-server: $schema=../schemas/airframe.schema.json
# my_hex: an example design, not a built vehicle - a heavier hexarotor than h6 with longer arms,
# 5-inch 4-pitch propellers and a 4S battery. Copy this file and change it: every field is checked
# when it loads (`mjrotor schema airframe` shows them all), and `mjrotor run my_hex.yaml`
# flies it. Numbers people write (1e-3, 2.5E-3) are read as floats.
# Aerodynamics (k_d, k_z, drag): estimated, not measured (mjrotor.model.aerodynamics, docs/physics.md):
#   rotor drag and induced inflow by blade-element momentum theory from the propeller's C_T, C_P, pitch
#   and diameter; body drag from the drawn frame's projected areas x C_D 1.1. `mjrotor analyze my_hex --aero`.
name: my_hex
description: "example design: hexarotor, 360 mm wheelbase, 5040 propellers, 4S"
mass: 0.95                  # kg, all-up
inertia: [4.2e-3, 4.5e-3, 8.3e-3]   # kg m^2 [Ixx, Iyy, Izz] about the COG (a box hub + six arms + motors)
layout: hex_x               # PX4 motor numbering and spins
arm_length: 0.18            # m, rotor centre to the COG
propulsion:
  propeller: "5040_2"       # from assets/propellers.yaml (mjrotor reads 5040_2 unquoted as the name too;
                            #   quoted, the file stays a name to any YAML 1.1 reader, which takes it for 50402)
  omega_max: 2400.0         # rad/s: a 2207-class motor on 4S
  motor_time_constant: 0.02 # s
  rotor_inertia: 6e-6       # kg m^2
  k_d: 6.29e-06             # N/(m/s)/(rad/s): rotor drag (H-force), rigid-blade BEMT of the 5040_2
  k_z: 5.22e-05             # N/(m/s)/(rad/s): induced inflow, the 5040_2's BEMT gust response
drag:                       # parasitic drag of the frame as drawn: 1/2 rho C_D A, C_D 1.1 (Hoerner)
  c_Dx: 0.0079              # N/(m/s)^2; A 117 cm^2 seen from the front
  c_Dy: 0.00754             # A 112 cm^2 from the side
  c_Dz: 0.0137              # A 204 cm^2 from above
power: {motor_efficiency: 0.78, esc_efficiency: 0.92, avionics_power: 4.0}   # W
battery: {cells: 4, capacity_mah: 2600, usable_fraction: 0.8, cell_resistance: 0.006}
simulation: {timestep: 0.001, integrator: rk4}
