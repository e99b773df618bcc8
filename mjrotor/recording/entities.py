"""Entity paths of an mjrotor recording: one table, read by the writer, the blueprint and the tests.

The 3D scene lives under ``world`` (E-frame, Z up); the vehicle's pose is the transform of
``world/vehicle`` (B-frame -> E-frame), so everything under it is drawn in the body frame.
Time series live under ``timeseries``, static documents under ``docs``.
"""

from __future__ import annotations

TIMELINE = "sim_time"  # the one timeline: simulated time, a duration in seconds

WORLD = "world"
VEHICLE = "world/vehicle"  # Transform3D over time: translation = xi, rotation = body attitude
VEHICLE_MESH = "world/vehicle/mesh"  # static Mesh3D, body frame
VEHICLE_MARKER = "world/vehicle/marker"  # static Points3D at the COG, sized in screen points: findable from afar
THRUST = "world/vehicle/thrust"  # Arrows3D over time, body frame, one arrow per rotor
PATH = "world/path"  # static LineStrips3D: the flown path
TARGET_PATH = "world/target_path"  # static LineStrips3D: the controller's reference path (closed loop only)

SERIES = "timeseries"
POSITION = "timeseries/position"  # xi, m (E-frame)
POSITION_TARGET = "timeseries/position/target"  # the controller's reference position, m (closed loop only)
EULER = "timeseries/euler"  # eta = [phi theta psi], rad
VELOCITY = "timeseries/velocity"  # xi_dot, m/s (E-frame)
VELOCITY_BODY = "timeseries/velocity_body"  # v^B, m/s
RATES = "timeseries/omega_body"  # omega^B, rad/s
ROTOR_SPEED = "timeseries/rotor_speed"
ROTOR_CMD = "timeseries/rotor_speed/commanded"  # w commanded, rad/s, one series per rotor
ROTOR_ACTUAL = "timeseries/rotor_speed/actual"  # w actual (lagged), rad/s
FORCE = "timeseries/force_body"  # Fx Fy Fz, N (B-frame)
TORQUE = "timeseries/torque_body"  # Tphi Ttheta Tpsi, N m (B-frame)
DISTURBANCE = "timeseries/disturbance"  # d of eq. (9), logged only when not zero
POWER = "timeseries/power"
SHAFT_POWER = "timeseries/power/shaft"  # sum_i d_i w_i^3, W
ELECTRICAL_POWER = "timeseries/power/electrical"  # W, when the airframe has a power train
CROSSCHECK = "timeseries/crosscheck"
POSITION_ERROR = "timeseries/crosscheck/position_error"  # |xi_mujoco - xi_analytic|, m
ATTITUDE_ERROR = "timeseries/crosscheck/attitude_error"  # angle of the relative rotation, rad

EVENTS = "events"  # TextLog

DOCS = "docs"
DOC_SUMMARY = "docs/summary"
DOC_RUN = "docs/run"
DOC_AIRFRAME = "docs/airframe"
DOC_CAS = "docs/cas_matrix"
DOC_CONTROLLER = "docs/controller"  # the controller's gains (closed loop only)
