"""The vehicle and its world as ``mujoco.MjSpec``: built with MjSpec calls, compiled, attached, exported.

:func:`vehicle_spec` is one free body ``vehicle`` with an explicit inertial at the COG (pos 0:
the free joint takes torques about the body origin), one site per rotor at its COG-relative
position with ``zaxis`` = rotor axis, one ``general`` actuator per rotor on its site with
``gear = "0 0 b 0 0 P_i d"`` (ctrl = w_i^2 gives exactly CAS column i, eq. 16) and the motor's
dynamics; the drawn parts (:mod:`mjrotor.model.geometry`) and the landing gear
(:mod:`mjrotor.model.collision`), none with mass; the sensors' sites, MuJoCo's sensors and the
onboard camera of the ``sensors`` and ``camera`` sections (:mod:`mjrotor.model.mounts`).
Alone it is today's free flight: contacts are off. :func:`world_spec` adds a ground plane at
``ground`` (m) with contacts on (``contacts=False``: the plane is drawn only, and passing through
it is the engine's error). A scene can take the
vehicle in with ``scene.attach(vehicle_spec(af), frame=..., prefix="v1/")`` (one fresh spec per
attach: an attached body is moved, not copied).

``MjSpec.to_xml`` writes 6 significant digits (and drops an explicit full inertia), so the MJCF
export is :func:`mjrotor.model.xmlwriter.write_mjcf`, which writes these specs' numbers with
``repr``: the file compiles to the same model, bit for bit (tests/test_world_spec.py).
:func:`world_spec_and_children` also gives the vehicle body's children as added, in order, with
which that writer walks the body in linear time (MuJoCo's lists of a body's children are
quadratic: see :mod:`mjrotor.model.xmlwriter`).
"""

from __future__ import annotations

import mujoco
import numpy as np

from ..util.constants import GRAVITY, MOTOR_OFF
from ..util.errors import AirframeError
from .airframe import Airframe
from .collision import gear_parts, is_colliding
from .geometry import Part, vehicle_parts
from .mounts import add_onboard
from .xmlwriter import Children

MJ_INTEGRATORS = {
    "rk4": mujoco.mjtIntegrator.mjINT_RK4,
    "euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
}
# the motor on w as mjrotor's engine runs it: dyntype="user" (the rotor speed w is the actuator's
# act) and gaintype="user" (force = w * w), with the motor's constants in dynprm, marked by MAGIC
MAGIC = 20261215.0
MOTOR_DYNPRM = ("tau_up", "tau_down", "slew_rate", "omega_min", "omega_max", "magic", "drag_per_inertia")
NUMERIC_NAME = "mjrotor"  # the custom numeric that holds the force model's parameters (physics.forcemodel)
VEHICLE_BODY = "vehicle"
ROOT_JOINT = "root"
GROUND_GEOM = "ground"
GROUND_SIZE = (10.0, 10.0, 0.1)
GROUND_RGBA = (0.8, 0.85, 0.8, 1.0)
VEHICLE_START = (0.0, 0.0, 1.0)
SITE_SIZE = 0.005
STANDALONE_LAG_NOTE = (
    "mjrotor's motor lags w (first order, spin-up/spin-down constants); plain MuJoCo cannot say that: "
    "here it is approximated by MuJoCo's filter on w^2 with the mean time constant"
)


def rotor_site_name(i: int) -> str:
    return f"rotor{i + 1}"


def motor_dynprm(p) -> list[float]:
    """dynprm of a rotor's actuator under the motor model on w (see MOTOR_DYNPRM)."""
    drag_per_j = p.d / p.rotor_inertia if p.rotor_inertia > 0 else 0.0
    return [p.tau_up, p.tau_down, p.slew_rate, p.omega_min, p.omega_max, MAGIC, drag_per_j]


def _zaxis(element, axis) -> None:
    element.alt.type = mujoco.mjtOrientation.mjORIENTATION_ZAXIS
    element.alt.zaxis = np.asarray(axis, dtype=float)


def _contact_params(airframe: Airframe) -> tuple[list[float], list[float]]:
    """The vehicle's friction and contact softness (they win over the other geom's: priority 1)."""
    g = airframe.landing_gear
    return [g.friction, 0.005, 0.0001], [g.time_constant, g.damping_ratio]


def _add_part(body, part: Part, contact: tuple[list[float], list[float]]):
    """The part as a massless geom of ``body`` (returned)."""
    G = mujoco.mjtGeom
    geom = body.add_geom(name=part.name, rgba=list(part.rgba), density=0.0, group=1)
    kind = part.kind
    if kind == "box":
        geom.type = G.mjGEOM_BOX
        geom.size = list(part.size)
        geom.pos = part.pos
    elif kind == "cylinder":
        geom.type = G.mjGEOM_CYLINDER
        geom.size = [part.size[0], part.size[1], 0.0]
        geom.pos = part.pos
        _zaxis(geom, part.axis)
    elif kind == "sphere":
        geom.type = G.mjGEOM_SPHERE
        geom.size = [part.size[0], 0.0, 0.0]
        geom.pos = part.pos
    else:
        geom.type = G.mjGEOM_CAPSULE
        geom.size = [part.size[0], 0.0, 0.0]
        a = part.pos - part.half_length * part.axis
        b = part.pos + part.half_length * part.axis
        geom.fromto = [*a.tolist(), *b.tolist()]
    if is_colliding(part):
        geom.priority = 1
        geom.friction, geom.solref = contact
    else:
        geom.contype, geom.conaffinity = 0, 0
    return geom


def vehicle_spec(
    airframe: Airframe,
    *,
    integrator: str | None = None,
    timestep: float | None = None,
    engine: tuple[int, int] | None = None,
    position=VEHICLE_START,
) -> mujoco.MjSpec:
    """The airframe as an MjSpec (see :func:`vehicle_spec_and_children`)."""
    return vehicle_spec_and_children(
        airframe, integrator=integrator, timestep=timestep, engine=engine, position=position
    )[0]


def vehicle_spec_and_children(
    airframe: Airframe,
    *,
    integrator: str | None = None,
    timestep: float | None = None,
    engine: tuple[int, int] | None = None,
    position=VEHICLE_START,
) -> tuple[mujoco.MjSpec, dict[str, Children]]:
    """The airframe as an MjSpec: the vehicle in free air, contacts off (settings default to the
    airframe's ``simulation`` block); and the vehicle body's geoms, sites and cameras as added
    ({``vehicle``: Children}, with which :func:`mjrotor.model.xmlwriter.write_mjcf` walks it in
    linear time).

    A standalone model by default: the motor on w, which plain MuJoCo cannot express, is MuJoCo's
    first-order filter on w^2 with the mean of the spin-up and spin-down constants (the spec's
    comment says so). ``engine=(numeric_size, nuserdata)`` builds the model mjrotor's engine runs
    instead: the motor on w as user dynamics and gain (mjrotor's callbacks), a custom numeric
    ``mjrotor`` of that size for the force model's parameters and that much userdata."""
    sim = airframe.simulation
    spec = mujoco.MjSpec()
    spec.modelname = airframe.name
    spec.compiler.degree = False
    spec.compiler.autolimits = True
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    opt = spec.option
    opt.timestep = float(timestep if timestep is not None else sim.timestep)
    opt.integrator = MJ_INTEGRATORS[(integrator or sim.integrator).lower()]
    opt.gravity = [0.0, 0.0, -GRAVITY]
    opt.density = 0.0
    opt.viscosity = 0.0
    opt.disableflags = int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 720
    light = spec.worldbody.add_light(name="sun", pos=[0.0, 0.0, 4.0], dir=[0.0, 0.0, -1.0])
    light.type = mujoco.mjtLightType.mjLIGHT_DIRECTIONAL
    body = spec.worldbody.add_body(name=VEHICLE_BODY, pos=np.asarray(position, dtype=float))
    body.add_freejoint(name=ROOT_JOINT)
    I = airframe.inertia
    body.mass = float(airframe.mass)
    body.ipos = [0.0, 0.0, 0.0]
    body.fullinertia = [I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]
    body.explicitinertial = True
    drawn = vehicle_parts(airframe)
    contact = _contact_params(airframe)
    kids = Children()
    kids.geoms = [_add_part(body, part, contact) for part in drawn + gear_parts(airframe, drawn)]
    for i, rotor in enumerate(airframe.rotors):
        site = body.add_site(name=rotor_site_name(i), pos=np.asarray(rotor.position, dtype=float))
        _zaxis(site, rotor.axis)
        site.size = [SITE_SIZE, SITE_SIZE, SITE_SIZE]
        site.group = 2
        kids.sites.append(site)
    onboard_sites, kids.cameras = add_onboard(spec, body, airframe)
    kids.sites += onboard_sites
    if engine is not None and engine[0] > 0:
        spec.add_numeric(name=NUMERIC_NAME, size=int(engine[0]))
    if engine is not None and engine[1] > 0:
        spec.nuserdata = int(engine[1])
    if engine is None and airframe.motor_model == "omega" and any(r.propulsion.tau_up > 0 for r in airframe.rotors):
        spec.comment = STANDALONE_LAG_NOTE
    D, Gn = mujoco.mjtDyn, mujoco.mjtGain
    for i, rotor in enumerate(airframe.rotors):
        p = rotor.propulsion
        act = spec.add_actuator(name=rotor.name, target=rotor_site_name(i))
        act.trntype = mujoco.mjtTrn.mjTRN_SITE
        act.gear = [0.0, 0.0, p.b, 0.0, 0.0, rotor.spin * p.d]
        low = 0.0
        lagged = p.tau_up > 0 or p.tau_down > 0
        dynprm = None
        if engine is not None and p.motor_model == "omega" and lagged:
            act.dyntype, act.gaintype = D.mjDYN_USER, Gn.mjGAIN_USER
            dynprm = motor_dynprm(p)
            low = MOTOR_OFF
        elif p.motor_model == "omega2" and p.motor_time_constant > 0:
            act.dyntype = D.mjDYN_FILTER
            dynprm = [p.motor_time_constant]
        elif lagged:
            act.dyntype = D.mjDYN_FILTER
            dynprm = [0.5 * (p.tau_up + p.tau_down)]
        if dynprm is not None:
            act.dynprm = dynprm + [0.0] * (10 - len(dynprm))
        act.ctrlrange = [low, p.omega_max**2]
    return spec, {VEHICLE_BODY: kids}


def add_ground(spec: mujoco.MjSpec, height: float = 0.0, *, contacts: bool = True) -> mujoco.MjSpec:
    """Put a ground plane at z = ``height`` into ``spec`` and turn contacts on (``contacts=False``:
    the plane is drawn only and contacts stay off)."""
    geom = spec.worldbody.add_geom(name=GROUND_GEOM, type=mujoco.mjtGeom.mjGEOM_PLANE)
    geom.size = list(GROUND_SIZE)
    geom.rgba = list(GROUND_RGBA)
    geom.pos = [0.0, 0.0, float(height)]
    geom.density = 0.0
    geom.group = 1
    geom.contype, geom.conaffinity = (1, 1) if contacts else (0, 0)
    if contacts:
        spec.option.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    return spec


def world_spec(
    airframe: Airframe,
    *,
    ground: float | None = 0.0,
    contacts: bool = True,
    integrator: str | None = None,
    timestep: float | None = None,
    engine: tuple[int, int] | None = None,
    position=VEHICLE_START,
) -> mujoco.MjSpec:
    """The vehicle in a world: a ground plane at z = ``ground`` with contacts on by default
    (``ground=None``: free flight, no ground, the vehicle spec alone)."""
    return world_spec_and_children(
        airframe, ground=ground, contacts=contacts, integrator=integrator, timestep=timestep, engine=engine,
        position=position,
    )[0]


def world_spec_and_children(
    airframe: Airframe,
    *,
    ground: float | None = 0.0,
    contacts: bool = True,
    integrator: str | None = None,
    timestep: float | None = None,
    engine: tuple[int, int] | None = None,
    position=VEHICLE_START,
) -> tuple[mujoco.MjSpec, dict[str, Children]]:
    """:func:`world_spec`, and the vehicle body's children as added (see
    :func:`vehicle_spec_and_children`): what :func:`mjrotor.model.mjcf.to_mjcf` writes."""
    spec, children = vehicle_spec_and_children(
        airframe, integrator=integrator, timestep=timestep, engine=engine, position=position
    )
    if ground is not None:
        add_ground(spec, ground, contacts=contacts)
    return spec, children


def compile_spec(spec: mujoco.MjSpec, airframe: Airframe) -> mujoco.MjModel:
    """The compiled model; should MuJoCo's compiler refuse it, an AirframeError naming the file."""
    try:
        return spec.compile()
    except ValueError as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise AirframeError(f"MuJoCo's compiler refuses the model: {first[:300]}", source=airframe.source) from None
