# yaml-language-server: $schema=../../schemas/reference.schema.json
# Two laps of a 2 m x 1 m figure-eight at 1.2 m height, 4 s per lap.
# python -m mjrotor.run x4 --scenario track --param reference=scripts/references/figure8.yaml --param height=1.2 --duration 11
kind: figure8
center: [0.0, 0.0, 1.2]    # m
size: 1.0                  # m: x = size sin(phi), y = size/2 sin(2 phi)
period: 4.0                # s per lap
laps: 2
ramp: 2.0                  # s to speed up, and to slow down at the end
yaw_deg: 0
