# A sweep file (mjrotor sweep examples/study.yaml): its runs are the product of the axes below.
name: study
airframes: [x4, h6, my_hex.yaml]          # shipped names or paths (relative to this file)
propellers: ["5030_2", "5040_2"]          # sets propulsion.propeller; "TOP/BOTTOM" for coaxial pairs
batteries: [{name: 4S, cells: 4, capacity_mah: 1300}]   # merged over the airframe's battery
fields:                                   # any airframe field by path, each with its values
  mass: [0.45, 0.55]
  propulsion.omega_max: [2000.0, 2200.0]
scenarios:                                # a name, or name/duration/params; a list is an axis
  - climb_max
  - {name: step_roll, duration: 1.0, params: {fraction: [0.1, 0.2]}}
seeds: 2                                  # with perturb: initial-state noise drawn from each seed
perturb: {euler_deg: 2.0, omega_body_rad_s: 0.1}
model: full                               # or paper: the paper's idealised model for every run
