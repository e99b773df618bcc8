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

from ..util.constants import GRAVITY
from ..util.errors import AirframeError
from .airframe import Airframe
from .geometry import vehicle_parts

MJ_INTEGRATORS = {"rk4": "RK4", "euler": "Euler", "implicitfast": "implicitfast"}
VEHICLE_BODY = "vehicle"
ROOT_JOINT = "root"


def _f(x: float) -> str:
    x = float(x)
    return "0" if x == 0 else repr(x)


def _v(values) -> str:
    return " ".join(_f(v) for v in np.asarray(values, dtype=float).ravel())


def rotor_site_name(i: int) -> str:
    return f"rotor{i + 1}"


def to_mjcf(
    airframe: Airframe, *, integrator: str | None = None, timestep: float | None = None, ground: bool | None = None
) -> str:
    """MJCF text of the airframe (settings default to the airframe's ``simulation`` block)."""
    sim = airframe.simulation
    integ = MJ_INTEGRATORS[(integrator or sim.integrator).lower()]
    dt = timestep if timestep is not None else sim.timestep
    with_ground = sim.ground if ground is None else ground
    I = airframe.inertia
    out: list[str] = []
    w = out.append
    w(f"<mujoco model={quoteattr(airframe.name)}>")
    w('  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>')
    w(f'  <option timestep="{_f(dt)}" integrator="{integ}" gravity="0 0 {_f(-GRAVITY)}" density="0" viscosity="0">')
    w('    <flag contact="disable"/>')
    w("  </option>")
    w('  <visual><global offwidth="1280" offheight="720"/></visual>')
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
    w("    </body>")
    w("  </worldbody>")
    w("  <actuator>")
    for i, rotor in enumerate(airframe.rotors):
        p = rotor.propulsion
        gear = _v([0.0, 0.0, p.b, 0.0, 0.0, rotor.spin * p.d])
        lag = ""
        if p.motor_time_constant > 0:
            lag = f' dyntype="filter" dynprm="{_f(p.motor_time_constant)}"'
        w(
            f'    <general name={quoteattr(rotor.name)} site="{rotor_site_name(i)}" gear="{gear}" '
            f'ctrlrange="0 {_f(p.omega_max**2)}"{lag}/>'
        )
    w("  </actuator>")
    w("</mujoco>")
    return "\n".join(out) + "\n"


def build_model(airframe: Airframe, **settings) -> mujoco.MjModel:
    """The compiled MuJoCo model of the airframe (see :func:`to_mjcf` for the settings).

    The airframe schema makes every check MuJoCo's compiler makes first, with the field path;
    should the compiler still refuse the model, that is an AirframeError naming the file."""
    return compile_mjcf(to_mjcf(airframe, **settings), airframe)


def compile_mjcf(text: str, airframe: Airframe) -> mujoco.MjModel:
    try:
        return mujoco.MjModel.from_xml_string(text)
    except ValueError as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise AirframeError(f"MuJoCo's compiler refuses the model: {first[:300]}", source=airframe.source) from None
