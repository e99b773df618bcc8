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
PATH = "world/path"  # LineStrips3D over time, one segment [p(k-1), p(k)] per row: the flown path up to now
TARGET_PATH = "world/target_path"  # static Points3D, dotted: the controller's whole reference path (closed loop)
TARGET = "world/target"  # Points3D over time: where the reference is now (closed loop only)
WIND_ARROW = "world/wind"  # Arrows3D over time at the vehicle, E-frame: the wind (when not calm)
SCENE = "world/scene"  # a flight in a scene: static geoms, world/scene/<body>/<geom> (Transform3D + primitive)
OTHER_VEHICLES = "world/vehicles"  # many vehicles: every one after the first, world/vehicles/<name> (pose over time)
OTHER_PATHS = "world/paths"  # their flown paths, world/paths/<name>
COLLISIONS = "world/collisions"  # Points3D: the contact points of the collisions so far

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
ROTOR_LIMIT = "timeseries/rotor_speed/limit"  # w_max, rad/s (one line per distinct value)
FORCE = "timeseries/force_body"  # Fx Fy Fz, N (B-frame)
TORQUE = "timeseries/torque_body"  # Tphi Ttheta Tpsi, N m (B-frame)
DISTURBANCE = "timeseries/disturbance"  # d of eq. (9), logged only when not zero
POWER = "timeseries/power"
SHAFT_POWER = "timeseries/power/shaft"  # sum_i d_i w_i^3, W
ELECTRICAL_POWER = "timeseries/power/electrical"  # W, when the airframe has a power train
CROSSCHECK = "timeseries/crosscheck"
POSITION_ERROR = "timeseries/crosscheck/position_error"  # |xi_mujoco - xi_analytic|, in 10^e m (series name)
ATTITUDE_ERROR = "timeseries/crosscheck/attitude_error"  # angle of the relative rotation, in 10^e rad
WIND = "timeseries/wind"  # the wind, E-frame, m/s (logged only when not calm)

EVENTS = "events"  # TextLog

DOCS = "docs"
DOC_SUMMARY = "docs/summary"
DOC_RUN = "docs/run"
DOC_AIRFRAME = "docs/airframe"
DOC_CAS = "docs/cas_matrix"
DOC_CONTROLLER = "docs/controller"  # the controller's gains (closed loop only)
