"""Airframe -> MJCF text, and the MuJoCo model built from it.

One free body ``vehicle`` with an explicit inertial at the COG (pos 0: the free joint takes
torques about the body origin); one site per rotor at its COG-relative position with
``zaxis`` = rotor axis; one ``general`` actuator per rotor on its site with
``gear = "0 0 b 0 0 P_i d"``, so that ctrl = w_i^2 gives exactly CAS column i (eq. 16), and
``dyntype="filter"`` for the motor lag (it lags w^2). Visual geoms add no mass and no contacts.
Floats are written with ``repr`` so the model holds the airframe's numbers to the last bit.

    mjrotor mjcf h6 -o h6.xml          # the command line: mjrotor.cli.mjcf
"""

from __future__ import annotations

from xml.sax.saxutils import quoteattr

import mujoco
import numpy as np

from ..util.callbacks import python_callbacks_suspended
from ..util.constants import GRAVITY
from ..util.errors import AirframeError
from .airframe import Airframe
from .geometry import vehicle_parts

MJ_INTEGRATORS = {"rk4": "RK4", "euler": "Euler", "implicitfast": "implicitfast"}
# the motor on w as mjrotor's engine runs it: dyntype="user" (the rotor speed w is the actuator's
# act) and gaintype="user" (force = w * w), with the motor's constants in dynprm, marked by MAGIC
MAGIC = 20261215.0
MOTOR_DYNPRM = ("tau_up", "tau_down", "slew_rate", "omega_min", "omega_max", "magic", "drag_per_inertia")
# a command below 0 switches an mjrotor motor off (no torque; the rotor free-wheels): its ctrlrange
MOTOR_OFF = -1.0
VEHICLE_BODY = "vehicle"
ROOT_JOINT = "root"


def _f(x: float) -> str:
    x = float(x)
    return "0" if x == 0 else repr(x)


def _v(values) -> str:
    return " ".join(_f(v) for v in np.asarray(values, dtype=float).ravel())


# the sites and MuJoCo sensors of an airframe's ``sensors`` section (mjrotor.sensors reads them by name)
SENSOR_SITE = {k: f"sensor_{k}" for k in ("imu", "magnetometer", "barometer", "gps", "mocap", "rangefinder")}
MJ_SENSORS = {  # kind -> ((MuJoCo sensor element, name), ...)
    "imu": (("accelerometer", "imu_accel"), ("gyro", "imu_gyro")),
    "magnetometer": (("magnetometer", "mag_field"),),
    "barometer": (("framepos", "baro_pos"),),
    "gps": (("framepos", "gps_pos"), ("framelinvel", "gps_vel")),
    "mocap": (("framepos", "mocap_pos"), ("framequat", "mocap_quat")),
    "rangefinder": (("rangefinder", "range"),),
}
CAMERA_NAME = "onboard"
# a camera that looks forward (optical axis body +x, image up body +z) in MuJoCo's camera frame
# (looking along -z, image up +y): its x, y, z axes are body -y, +z, -x
FORWARD_CAMERA = np.array([[0.0, 0.0, -1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


def _mount_quat(orientation_deg, base: np.ndarray | None = None) -> np.ndarray:
    from ..util.rotations import euler_to_matrix

    R = euler_to_matrix(np.radians(np.asarray(orientation_deg, dtype=float)))
    if base is not None:
        R = R @ base
    q = np.empty(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R).ravel())
    return q


def _sensor_sites(airframe: Airframe) -> list[str]:
    out = []
    sensors = airframe.sensors
    if sensors is not None:
        for kind in sensors.kinds():
            sec = getattr(sensors, kind)
            out.append(
                f'      <site name="{SENSOR_SITE[kind]}" pos="{_v(sec.position)}" '
                f'quat="{_v(_mount_quat(sec.orientation))}" '
                'size="0.004" group="3"/>'
            )
    cam = airframe.camera
    if cam is not None:
        q = _mount_quat(cam.orientation, FORWARD_CAMERA)
        pose = f'pos="{_v(cam.position)}" quat="{_v(q)}"'
        out.append(f'      <camera name="{CAMERA_NAME}" {pose} fovy="{_f(cam.fovy)}"/>')
    return out


def _sensor_elements(airframe: Airframe) -> list[str]:
    sensors = airframe.sensors
    if sensors is None or not sensors.kinds():
        return []
    out = ["  <sensor>"]
    for kind in sensors.kinds():
        site = SENSOR_SITE[kind]
        for element, name in MJ_SENSORS[kind]:
            if element.startswith("frame"):
                out.append(f'    <{element} name="{name}" objtype="site" objname="{site}"/>')
            else:
                out.append(f'    <{element} name="{name}" site="{site}"/>')
    out.append("  </sensor>")
    return out


def rotor_site_name(i: int) -> str:
    return f"rotor{i + 1}"


def motor_dynprm(p) -> list[float]:
    """dynprm of a rotor's actuator under the motor model on w (see MOTOR_DYNPRM)."""
    drag_per_j = p.d / p.rotor_inertia if p.rotor_inertia > 0 else 0.0
    return [p.tau_up, p.tau_down, p.slew_rate, p.omega_min, p.omega_max, MAGIC, drag_per_j]


def to_mjcf(
    airframe: Airframe,
    *,
    integrator: str | None = None,
    timestep: float | None = None,
    ground: bool | None = None,
    engine: tuple[int, int] | None = None,
) -> str:
    """MJCF text of the airframe (settings default to the airframe's ``simulation`` block).

    A standalone model by default: the motor on w, which plain MuJoCo cannot express, is written
    as MuJoCo's first-order filter on w^2 with the mean of the spin-up and spin-down constants
    (a comment says so). ``engine=(numeric_size, nuserdata)`` writes the model mjrotor's engine
    runs instead: the motor on w as user dynamics and gain (mjrotor's callbacks), a custom numeric
    ``mjrotor`` of that size for the force model's parameters and that much userdata."""
    sim = airframe.simulation
    integ = MJ_INTEGRATORS[(integrator or sim.integrator).lower()]
    dt = timestep if timestep is not None else sim.timestep
    with_ground = sim.ground if ground is None else ground
    I = airframe.inertia
    out: list[str] = []
    w = out.append
    w(f"<mujoco model={quoteattr(airframe.name)}>")
    w('  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>')
    mag = airframe.sensors.magnetometer if airframe.sensors is not None else None
    magnetic = f' magnetic="{_v(mag.field)}"' if mag is not None else ""
    w(
        f'  <option timestep="{_f(dt)}" integrator="{integ}" gravity="0 0 {_f(-GRAVITY)}" density="0" viscosity="0"'
        f"{magnetic}>"
    )
    w('    <flag contact="disable"/>')
    w("  </option>")
    cam = airframe.camera
    offw, offh = (1280, 720) if cam is None else (max(1280, cam.width), max(720, cam.height))
    w(f'  <visual><global offwidth="{offw}" offheight="{offh}"/></visual>')
    w("  <default>")
    w('    <geom contype="0" conaffinity="0" group="1" density="0"/>')
    w("  </default>")
    w("  <worldbody>")
    w('    <light name="sun" pos="0 0 4" dir="0 0 -1" directional="true"/>')
    if with_ground:
        w('    <geom name="ground" type="plane" size="10 10 0.1" rgba="0.8 0.85 0.8 1"/>')
    w(f'    <body name="{VEHICLE_BODY}" pos="0 0 1">')
    w(f'      <freejoint name="{ROOT_JOINT}"/>')
    w(
        f'      <inertial pos="0 0 0" mass="{_f(airframe.mass)}" '
        f'fullinertia="{_v([I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]])}"/>'
    )
    for part in vehicle_parts(airframe):
        rgba = _v(part.rgba)
        if part.kind == "box":
            w(f'      <geom name="{part.name}" type="box" size="{_v(part.size)}" pos="{_v(part.pos)}" rgba="{rgba}"/>')
        elif part.kind == "cylinder":
            w(
                f'      <geom name="{part.name}" type="cylinder" size="{_v(part.size)}" pos="{_v(part.pos)}" '
                f'zaxis="{_v(part.axis)}" rgba="{rgba}"/>'
            )
        else:
            a = part.pos - part.half_length * part.axis
            b = part.pos + part.half_length * part.axis
            w(
                f'      <geom name="{part.name}" type="capsule" size="{_v(part.size)}" fromto="{_v(np.r_[a, b])}" '
                f'rgba="{rgba}"/>'
            )
    for i, rotor in enumerate(airframe.rotors):
        w(
            f'      <site name="{rotor_site_name(i)}" pos="{_v(rotor.position)}" zaxis="{_v(rotor.axis)}" '
            f'size="0.005" group="2"/>'
        )
    out.extend(_sensor_sites(airframe))
    w("    </body>")
    w("  </worldbody>")
    if engine is not None and engine[0] > 0:
        w(f'  <custom><numeric name="mjrotor" size="{int(engine[0])}"/></custom>')
    if engine is not None and engine[1] > 0:
        w(f'  <size nuserdata="{int(engine[1])}"/>')
    w("  <actuator>")
    if engine is None and airframe.motor_model == "omega" and any(r.propulsion.tau_up > 0 for r in airframe.rotors):
        w("    <!-- mjrotor's motor lags w (first order, spin-up/spin-down constants); plain MuJoCo cannot say that:")
        w("         here it is approximated by MuJoCo's filter on w^2 with the mean time constant -->")
    for i, rotor in enumerate(airframe.rotors):
        p = rotor.propulsion
        gear = _v([0.0, 0.0, p.b, 0.0, 0.0, rotor.spin * p.d])
        lag = ""
        low = "0"
        lagged = p.tau_up > 0 or p.tau_down > 0
        if engine is not None and p.motor_model == "omega" and lagged:
            lag = f' dyntype="user" gaintype="user" dynprm="{_v(motor_dynprm(p))}"'
            low = _f(MOTOR_OFF)
        elif p.motor_model == "omega2" and p.motor_time_constant > 0:
            lag = f' dyntype="filter" dynprm="{_f(p.motor_time_constant)}"'
        elif lagged:
            lag = f' dyntype="filter" dynprm="{_f(0.5 * (p.tau_up + p.tau_down))}"'
        w(
            f'    <general name={quoteattr(rotor.name)} site="{rotor_site_name(i)}" gear="{gear}" '
            f'ctrlrange="{low} {_f(p.omega_max**2)}"{lag}/>'
        )
    w("  </actuator>")
    out.extend(_sensor_elements(airframe))
    w("</mujoco>")
    return "\n".join(out) + "\n"


def build_model(airframe: Airframe, **settings) -> mujoco.MjModel:
    """The compiled MuJoCo model of the airframe (see :func:`to_mjcf` for the settings).

    The airframe schema makes every check MuJoCo's compiler makes first, with the field path;
    should the compiler still refuse the model, that is an AirframeError naming the file."""
    return compile_mjcf(to_mjcf(airframe, **settings), airframe)


def compile_mjcf(text: str, airframe: Airframe) -> mujoco.MjModel:
    try:
        with python_callbacks_suspended():
            return mujoco.MjModel.from_xml_string(text)
    except ValueError as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise AirframeError(f"MuJoCo's compiler refuses the model: {first[:300]}", source=airframe.source) from None
