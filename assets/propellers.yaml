# yaml-language-server: $schema=../schemas/propellers.schema.json
# mjrotor propeller database: static coefficients of every propeller of the paper's Table 1
# (Kotarski et al., "Mathematical Modelling and Dynamics Analysis of Flat Multirotor Configurations").
#
# The paper's own measurements (its Figs. 5-6) are not published, so every entry stands in for the
# paper's propeller with a measured or published propeller of (nearly) the same size, pitch and blade
# count, and says which one (stands_in_for), how its numbers were obtained (method, quality) and where
# they come from (citation). The numbers are copied from tests/data/propeller_candidates.csv.
#
# Conventions: n in rev/s, omega = 2 pi n, T = C_T rho n^2 D^4 = b omega^2,
# P = C_P rho n^3 D^5, Q = P / omega = d omega^2, hence
#     b = C_T rho D^4 / (4 pi^2)    d = C_P rho D^5 / (8 pi^3)
# with rho = air_density below and D = diameter_in of the propeller the data were measured on
# (which can differ from the nominal size in the name, e.g. 4045_2_BN -> APC 4.2x4).
#
# Choice of stand-in, in order of preference: a UIUC static test (measured); a UIUC forward-flight
# J-sweep extrapolated to J = 0 (expect C_T ~5-15 % above a true static test); APC's published
# vortex-theory prediction. Thrust-stand data with thrust only (no torque) gives C_T but no C_P and is
# not used alone. Entries with `scaled_from` are derived by blade-count scaling (section
# blade_scaling): C_T and C_P of the 2-blade entry times the ratios measured on 3- and 4-blade props.
# "BN" (bull-nose blade tips) is not modelled by any data here; 4045_3_BN is scaled from the 4045_2_BN
# stand-in so that it keeps the same base propeller.
# Names are quoted: a YAML 1.1 reader takes an unquoted 5030_2 for the integer 50302 (mjrotor reads
# YAML 1.2 numbers, where it is the string 5030_2, and accepts both).

air_density: 1.225   # kg/m^3, ISA sea level (mjrotor.constants.AIR_DENSITY)

citations:
  uiuc_static: >-
    UIUC Propeller Data Site (J. B. Brandt, R. W. Deters, G. K. Ananda, O. D. Dantsker, M. S. Selig),
    https://m-selig.ae.illinois.edu/props/propDB.html - static test file (mean of the rows >= 4000 rpm),
    as quoted in github pavanandrea/qprop.c validation/apc_4.2x4/uiuc_data
  uiuc_static_2nd_hand: >-
    UIUC Propeller Data Site (Brandt, Deters, Ananda, Dantsker, Selig) - static test files, means over
    all rows as quoted in github SakalioLabs/FPV-Dronecraft docs
  uiuc_sweep: >-
    UIUC Propeller Data Site (Brandt, Deters, Ananda, Dantsker, Selig), vol. 1/2 - forward-flight
    J-sweeps (highest-rpm run) extrapolated to J = 0, as tabulated in github
    Piotrek2133/Drone-Propellers-Optimizer volume2_exp.csv
  apc: >-
    APC Propellers published performance file (vortex-theory prediction), J = 0 row, via github
    SizingLab/FAST-UAV src/fastuav/data/catalogues/Propeller/APC_propellers_MR.csv (APC copyright)
  blade_scaling: >-
    tests/data/blade_count_scaling.csv: C_T and C_P of 3- and 4-blade UIUC props (nr640,
    da4022, da4052 families, UIUC Propeller Data Site) against the 2-blade prop of the same family

# Blade-count scaling: ratios against the 2-blade prop of the same family (family, blades, C_T ratio,
# C_P ratio). A tabulated blade count uses the mean ratio over the families; any other count uses the
# power law ratio = (blades / 2)^k with k fitted in log space (least squares through the origin) to
# all rows - an extrapolation beyond the data.
blade_scaling:
  citation: blade_scaling
  ratios:
    - [nr640, 3, 1.406, 1.414]
    - [nr640, 4, 1.617, 1.846]
    - [da4022, 3, 1.356, 1.398]
    - [da4022, 4, 1.630, 1.787]
    - [da4052, 3, 1.283, 1.345]
    - [da4052, 4, 1.509, 1.685]

propellers:
  "4040_2":
    diameter_in: 4.0
    pitch_in: 4.0
    blades: 2
    ct: 0.1772
    cp: 0.1326
    stands_in_for: UIUC gwsdd 4.0x4.0 (GWS direct drive 4x4)
    method: forward-flight J-sweep extrapolated to J = 0 (rpm 4035-10060)
    quality: extrapolated
    citation: uiuc_sweep

  "4045_2_BN":
    diameter_in: 4.2
    pitch_in: 4.0
    blades: 2
    ct: 0.1292
    cp: 0.1099
    stands_in_for: APC 4.2x4 free-flight (UIUC apcff_4.2x4_static_0615rd), the closest 4-inch 2-blade of pitch ~4
    method: static test, mean of the rows >= 4000 rpm (rpm 4007-9880)
    quality: measured
    citation: uiuc_static
    notes: not a bull-nose propeller; pitch 4.0 against the nominal 4.5

  "4045_3":
    diameter_in: 4.3
    pitch_in: 3.5
    blades: 3
    ct: 0.1815
    cp: 0.1072
    stands_in_for: UIUC mit 4.3x3.5 3-blade (MicroInvent)
    method: forward-flight J-sweep extrapolated to J = 0 (rpm 6042-9055)
    quality: extrapolated
    citation: uiuc_sweep
    notes: the only measured 4-inch-class 3-blade prop in the reference data; pitch 3.5 against 4.5

  "4045_3_BN":
    scaled_from: "4045_2_BN"
    blades: 3
    pitch_in: 4.0
    notes: blade-count scaled from the 4045_2_BN stand-in (APC 4.2x4); bull-nose tips not modelled

  "5030_2":
    diameter_in: 5.0
    pitch_in: 3.0
    blades: 2
    ct: 0.1157
    cp: 0.0471
    stands_in_for: UIUC gwsdd 5.0x3.0 (GWS direct drive 5x3)
    method: forward-flight J-sweep extrapolated to J = 0 (rpm 5039-9047)
    quality: extrapolated
    citation: uiuc_sweep
    notes: APC's prediction for its 5x3E is C_T 0.1141, C_P 0.0504 (1.4 % less thrust, 7 % more power)

  "5030_3":
    diameter_in: 5.0
    pitch_in: 3.16
    blades: 3
    ct: 0.1085
    cp: 0.0622
    stands_in_for: UIUC NR640 5 in 15 deg 3-blade (nr640_5_15deg_3b_static_0696md)
    method: static test, mean over all rows (rpm 1482-9898)
    quality: measured (second-hand mean)
    citation: uiuc_static_2nd_hand
    notes: the J-sweep of the same prop extrapolated to J = 0 gives C_T 0.1291, C_P 0.0663

  "5040_2":
    diameter_in: 5.0
    pitch_in: 3.75
    blades: 2
    ct: 0.1310
    cp: 0.0699
    stands_in_for: UIUC da4052 5.0x3.75 2-blade
    method: forward-flight J-sweep extrapolated to J = 0 (rpm 6045-7039)
    quality: extrapolated
    citation: uiuc_sweep
    notes: >-
      same family as 5040_4 (and as the 5040_6 scaling base); a thrust stand gives C_T 0.1260 for a
      Gemfan 5x4 2-blade (StrawsonDesign/motor_propeller_testing), within 4 % of this value

  "5040_3":
    diameter_in: 5.0
    pitch_in: 4.0
    blades: 3
    ct: 0.1799
    cp: 0.1174
    stands_in_for: UIUC MicroInvent mit 5x4 3-blade (mit_5x4_static_0362rd)
    method: static test, mean over all rows (rpm 1596-6396)
    quality: measured (second-hand mean)
    citation: uiuc_static_2nd_hand

  "5040_4":
    diameter_in: 5.0
    pitch_in: 3.75
    blades: 4
    ct: 0.1977
    cp: 0.1178
    stands_in_for: UIUC da4052 5.0x3.75 4-blade
    method: forward-flight J-sweep extrapolated to J = 0 (rpm 6042-7050)
    quality: extrapolated
    citation: uiuc_sweep

  "5040_6":
    scaled_from: "5040_2"
    blades: 6
    notes: >-
      no 6-blade data: the blade-count power law is extrapolated beyond the 3-4 blade ratios it was
      fitted to; it raises the figure of merit with blade count, unlike real 6-blade props - treat
      with caution

  "5046_2_BN":
    diameter_in: 5.0
    pitch_in: 4.3
    blades: 2
    ct: 0.1522
    cp: 0.0730
    stands_in_for: UIUC gwsdd 5.0x4.3 (GWS direct drive 5x4.3)
    method: forward-flight J-sweep extrapolated to J = 0 (rpm 4046-8047)
    quality: extrapolated
    citation: uiuc_sweep
    notes: not a bull-nose propeller; pitch 4.3 against the nominal 4.6

  "5050_3_BN":
    diameter_in: 5.1
    pitch_in: 5.0
    blades: 3
    ct: 0.1447
    cp: 0.0930
    stands_in_for: APC 5.1x5.0E 3-blade
    method: manufacturer's vortex-theory prediction, J = 0 row
    quality: manufacturer prediction
    citation: apc
    notes: not a bull-nose propeller
