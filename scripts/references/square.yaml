# yaml-language-server: $schema=../../schemas/reference.schema.json
# A square waypoint tour at 1.5 m: minimum-jerk segments, rest to rest, turning to face each leg.
# python -m mjrotor.run h6 --scenario track --param reference=scripts/references/square.yaml --duration 16
kind: waypoints
speed: 1.0                 # m/s mean speed on segments that give no duration
waypoints:
  - {position: [0.0, 0.0, 1.5], duration: 2.0, hold: 0.5}
  - {position: [1.0, 0.0, 1.5], hold: 0.5}
  - {position: [1.0, 1.0, 1.5], yaw_deg: 90, hold: 0.5}
  - {position: [0.0, 1.0, 1.5], yaw_deg: 180, hold: 0.5}
  - {position: [0.0, 0.0, 1.5], yaw_deg: 270, hold: 0.5}
  - {position: [0.0, 0.0, 1.0], yaw_deg: 360}
