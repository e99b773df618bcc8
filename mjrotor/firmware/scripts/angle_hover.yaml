# angle_hover: the angle-mode flight of mjrotor's firmware-in-the-loop tests (docs/firmware.md).
# On the ground, disarmed; Betaflight calibrates its gyro in its first 1.25 s. Arm at 1.5 s, take off to
# 1.5 m and hover there 10 s with the roll, pitch and yaw sticks centred (the pilot keeps the height with
# the throttle; the metric max_tilt_deg is taken over the hover phase), descend onto the ground, throttle
# down, disarm.
description: "angle mode: arm on the ground, take off, hover 10 s, land, disarm"
hover: [5.0, 15.0]
duration: 20.0
steps:
  - {at: 0.0, arm: false, mode: angle, throttle: 0.0}
  - {at: 1.5, arm: true}
  - {at: 2.0, throttle: hold 1.5}
  - {at: 15.0, throttle: hold -1.0}
  - {at: 18.5, throttle: 0.0}
  - {at: 19.0, arm: false}
