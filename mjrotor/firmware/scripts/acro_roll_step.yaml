# acro_roll_step: a roll-rate step in acro mode (docs/firmware.md). Take off in angle mode to 1 m, switch
# to acro, hold the roll stick at half right for 0.3 s (Betaflight's rate curve says which rate that asks
# for), then as long at half left (back to about level), then angle mode again to level out, descend and
# land.
description: "acro mode: a roll-rate step (stick 0.5 right, then 0.5 left) in the air"
hover: [2.5, 2.7]
duration: 7.0
steps:
  - {at: 0.0, arm: false, mode: angle, throttle: 0.0}
  - {at: 1.5, arm: true}
  - {at: 1.6, throttle: hold 1.0}
  - {at: 2.7, mode: acro}
  - {at: 2.8, roll: 0.5}
  - {at: 3.1, roll: -0.5}
  - {at: 3.4, roll: 0.0, mode: angle}
  - {at: 4.0, throttle: hold -0.3}
  - {at: 6.0, throttle: 0.0}
  - {at: 6.5, arm: false}
