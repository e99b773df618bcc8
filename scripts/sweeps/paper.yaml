# yaml-language-server: $schema=../../schemas/sweep.schema.json
# The paper's whole analysis as one sweep (Kotarski et al., "Mathematical Modelling and Dynamics
# Analysis of Flat Multirotor Configurations"):
#   * Tables 2-3: hover autonomy of every layout with every propeller of the paper
#     (analysis.autonomy_min; mjrotor.analysis: hover allocation, shaft power d w^3, power train,
#     battery discharge with voltage sag);
#   * Fig. 7: the open-loop max-thrust climb (metric.climb_height_m against the closed form
#     metric.predicted_climb_height_m, and analysis.max_vertical_acceleration_m_s2);
#   * agility: open-loop torque steps in roll and pitch (metric.measured_mean_angular_accel_rad_s2),
#     a yaw spin-up (metric.measured_yaw_accel_rad_s2) and the torque authority over the inertia
#     (analysis.max_*_acceleration_rad_s2).
# Every flight is cross-checked against the analytic Newton-Euler model (crosscheck.*).
#
#   python -m mjrotor.sweep scripts/sweeps/paper.yaml --out sweeps_out/paper
#
# Masses, batteries and motors are those of the shipped airframes (airframes/*.yaml), the same
# for every propeller; the paper's own vehicles and measurements are not published, so the
# numbers differ from its tables (see README, "Sweeps").
name: paper
description: "Tables 2-3 (hover autonomy, layouts x propellers), Fig. 7 (max-thrust climb), agility"
model: paper              # the paper's idealised model: no rotor aerodynamics, body drag or ground effect
grids:
  - name: single                      # Table 2: single propulsion
    airframes: [x4, h6, o8]
    propellers: ["4045_2_BN", "4045_3_BN", "5030_2", "5040_2"]
  - name: coaxial                     # Table 3: coaxial propulsion, puller (top) / pusher (bottom)
    airframes: [y6, x8]
    propellers: ["4045_2_BN/4045_2_BN", "5030_2/5030_2", "5030_2/5040_2", "5040_2/5040_2"]
    fields:
      coax.model: [momentum]          # the lower rotor in the upper one's wake (momentum theory)
scenarios:
  - {name: climb_max, duration: 1.0}  # Fig. 7
  - {name: step_roll, duration: 1.0}
  - {name: step_pitch, duration: 1.0}
  - {name: spin_up, duration: 1.0}    # yaw: constant allocated yaw torque from rest (open loop)
