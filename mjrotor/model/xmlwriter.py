"""An exact MJCF writer for the specs mjrotor builds (``MjSpec.to_xml`` writes 6 significant digits).

:func:`write_mjcf` walks an :class:`mujoco.MjSpec` (compiler, option, visual size, lights,
geoms, bodies with a free joint and an explicit inertial, sites, cameras, custom numerics,
userdata, site actuators, site sensors, the magnetic field) and writes every number with ``repr``, so the file holds the
spec's doubles to the last bit and compiles to the same model (tests/test_world_spec.py compares
every array of the two compiled models). An element outside that set is an InputError naming it,
not a file that silently lacks it.

Linear in the number of elements: MuJoCo's own lists of a body's children (``body.geoms``,
``body.sites``, ``first_geom``/``next_geom``) find each next child by a scan from the start, so
walking a body of N geoms costs N^2 (30,006 geoms of 10,000 rotors: 2 s of the 3.6 s). The spec
builder (:func:`mjrotor.model.spec.world_spec_and_children`) hands the writer the children it
added, in order (:class:`Children`); the writer takes them where they are still the body's (its
first child and nothing after its last, one scan each) and MuJoCo's lists otherwise.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from xml.sax.saxutils import escape, quoteattr

import mujoco
import numpy as np

from ..util.errors import InputError

_INTEGRATOR_NAMES = {
    mujoco.mjtIntegrator.mjINT_RK4: "RK4",
    mujoco.mjtIntegrator.mjINT_EULER: "Euler",
    mujoco.mjtIntegrator.mjINT_IMPLICITFAST: "implicitfast",
    mujoco.mjtIntegrator.mjINT_IMPLICIT: "implicit",
}
_GEOM_TYPES = {
    mujoco.mjtGeom.mjGEOM_PLANE: ("plane", 3),
    mujoco.mjtGeom.mjGEOM_SPHERE: ("sphere", 1),
    mujoco.mjtGeom.mjGEOM_CAPSULE: ("capsule", 2),
    mujoco.mjtGeom.mjGEOM_CYLINDER: ("cylinder", 2),
    mujoco.mjtGeom.mjGEOM_BOX: ("box", 3),
    mujoco.mjtGeom.mjGEOM_ELLIPSOID: ("ellipsoid", 3),
}
_DYN = {mujoco.mjtDyn.mjDYN_NONE: None, mujoco.mjtDyn.mjDYN_FILTER: "filter", mujoco.mjtDyn.mjDYN_USER: "user",
        mujoco.mjtDyn.mjDYN_FILTEREXACT: "filterexact"}
_GAIN = {mujoco.mjtGain.mjGAIN_FIXED: None, mujoco.mjtGain.mjGAIN_USER: "user"}
_SENSORS = {  # MuJoCo sensor type -> (element, on a frame: objtype/objname, else site=)
    mujoco.mjtSensor.mjSENS_ACCELEROMETER: ("accelerometer", False),
    mujoco.mjtSensor.mjSENS_GYRO: ("gyro", False),
    mujoco.mjtSensor.mjSENS_MAGNETOMETER: ("magnetometer", False),
    mujoco.mjtSensor.mjSENS_RANGEFINDER: ("rangefinder", False),
    mujoco.mjtSensor.mjSENS_FRAMEPOS: ("framepos", True),
    mujoco.mjtSensor.mjSENS_FRAMEQUAT: ("framequat", True),
    mujoco.mjtSensor.mjSENS_FRAMELINVEL: ("framelinvel", True),
}
_DEFAULT_MAGNETIC = (0.0, -0.5, 0.0)  # MuJoCo's
_DEFAULT_FOVY = 45.0
_DEFAULT_FRICTION = (1.0, 0.005, 0.0001)
_DEFAULT_SOLREF = (0.02, 1.0)


def f(x: float) -> str:
    """A float as MJCF text, exactly (repr round-trips a double)."""
    x = float(x)
    return "0" if x == 0 else repr(x)


def v(values: Iterable[float]) -> str:
    """Numbers as MJCF text, exactly (see :func:`f`), separated by spaces."""
    seq = values.tolist() if isinstance(values, np.ndarray) else values
    return " ".join(["0" if x == 0 else repr(float(x)) for x in seq])


def _quote(text: str) -> str:
    """``quoteattr(text)``, without its five passes over a text that needs none (most names)."""
    return quoteattr(text) if _NEEDS_ESCAPE.search(text) else f'"{text}"'


_NEEDS_ESCAPE = re.compile('[&<>"\n\r\t]')  # what quoteattr changes (a lone ' stays, in double quotes)


def _attrs(pairs: list[tuple[str, str]]) -> str:
    """Attributes; names are quoted (escaped), numbers written as they are."""
    return "".join(f" {k}={_quote(val)}" if k in _TEXT else f' {k}="{val}"' for k, val in pairs)


_TEXT = frozenset(("name", "site", "target", "objname"))


def _orientation(el, pairs: list[tuple[str, str]]) -> None:
    O = mujoco.mjtOrientation
    if el.alt.type == O.mjORIENTATION_ZAXIS:
        pairs.append(("zaxis", v(el.alt.zaxis)))
    elif el.alt.type != O.mjORIENTATION_QUAT:
        raise InputError(f"the MJCF writer cannot write the orientation of {el.name!r} ({el.alt.type})")
    else:
        quat = el.quat.tolist()
        if quat != [1.0, 0.0, 0.0, 0.0]:
            pairs.append(("quat", v(quat)))


def _geom(g, pad: str) -> str:
    if g.type not in _GEOM_TYPES:
        raise InputError(f"the MJCF writer cannot write geom {g.name!r} of type {g.type}")
    kind, n = _GEOM_TYPES[g.type]
    pairs = [("name", g.name)] if g.name else []
    pairs.append(("type", kind))
    fromto, size = g.fromto.tolist(), g.size.tolist()
    if fromto[0] != fromto[0]:  # NaN: no fromto
        pairs.append(("size", v(size[:n])))
        pos = g.pos.tolist()
        if any(pos):
            pairs.append(("pos", v(pos)))
        _orientation(g, pairs)
    else:
        pairs += [("size", v(size[:1])), ("fromto", v(fromto))]
    pairs += [("contype", str(g.contype)), ("conaffinity", str(g.conaffinity)), ("group", str(g.group)),
              ("density", f(g.density))]
    if g.condim != 3:
        pairs.append(("condim", str(g.condim)))
    if g.priority:
        pairs.append(("priority", str(g.priority)))
    friction, solref = tuple(g.friction.tolist()), tuple(g.solref.tolist())
    if friction != _DEFAULT_FRICTION:
        pairs.append(("friction", v(friction)))
    if solref != _DEFAULT_SOLREF:
        pairs.append(("solref", v(solref)))
    pairs.append(("rgba", v(g.rgba)))
    return f"{pad}<geom{_attrs(pairs)}/>"


def _site(s, pad: str) -> str:
    pairs = [("name", s.name), ("pos", v(s.pos))]
    _orientation(s, pairs)
    pairs += [("size", v(s.size)), ("group", str(s.group))]
    return f"{pad}<site{_attrs(pairs)}/>"


def _camera(c, pad: str) -> str:
    if c.mode != mujoco.mjtCamLight.mjCAMLIGHT_FIXED or c.targetbody:
        raise InputError(f"the MJCF writer writes fixed cameras only, not {c.name!r}")
    pairs = [("name", c.name), ("pos", v(c.pos))]
    _orientation(c, pairs)
    if c.fovy != _DEFAULT_FOVY:
        pairs.append(("fovy", f(c.fovy)))
    return f"{pad}<camera{_attrs(pairs)}/>"


def _sensor(s) -> str:
    if s.type not in _SENSORS or s.objtype != mujoco.mjtObj.mjOBJ_SITE:
        raise InputError(f"the MJCF writer writes site sensors ({', '.join(e for e, _ in _SENSORS.values())}) "
                         f"only, not {s.name!r}")
    element, frame = _SENSORS[s.type]
    if s.type == mujoco.mjtSensor.mjSENS_RANGEFINDER and s.intprm.tolist() != [1, 0, 0]:
        raise InputError(f"the MJCF writer writes rangefinders of the distance only, not {s.name!r}")
    pairs = [("name", s.name)]
    pairs += [("objtype", "site"), ("objname", s.objname)] if frame else [("site", s.objname)]
    return f"    <{element}{_attrs(pairs)}/>"


@dataclass
class Children:
    """A body's geoms, sites and cameras in the order they were added (MjSpec element handles)."""

    geoms: list = field(default_factory=list)
    sites: list = field(default_factory=list)
    cameras: list = field(default_factory=list)


def _still_all(elements: list, first, following) -> bool:
    """``elements`` are still the body's children of one kind: its first is theirs and nothing
    comes after their last (children are only ever appended: no builder here deletes one)."""
    if not elements:
        return first() is None
    return first() == elements[0] and following(elements[-1]) is None


def _children(b, known: Mapping[str, Children]) -> tuple[list, list, list]:
    """The body's geoms, sites and cameras: the builder's lists where they are still exact, else
    MuJoCo's (a scan per child: quadratic, fine for a few)."""
    kids = known.get(b.name)
    if kids is None:
        return b.geoms, b.sites, b.cameras
    geoms = kids.geoms if _still_all(kids.geoms, b.first_geom, b.next_geom) else b.geoms
    sites = kids.sites if _still_all(kids.sites, b.first_site, b.next_site) else b.sites
    cameras = kids.cameras if _still_all(kids.cameras, b.first_camera, b.next_camera) else b.cameras
    return geoms, sites, cameras


def _body(b, depth: int, out: list[str], known: Mapping[str, Children]) -> None:
    pad = "  " * depth
    pairs = [("name", b.name), ("pos", v(b.pos))]
    _orientation(b, pairs)
    out.append(f"{pad}<body{_attrs(pairs)}>")
    for j in b.joints:
        if j.type != mujoco.mjtJoint.mjJNT_FREE:
            raise InputError(f"the MJCF writer writes free joints only, not {j.name!r}")
        out.append(f"{pad}  <freejoint{_attrs([('name', j.name)])}/>")
    if b.explicitinertial:
        if not np.isnan(b.fullinertia[0]):
            inertia = ("fullinertia", v(b.fullinertia))
        else:
            inertia = ("diaginertia", v(b.inertia))
        out.append(f"{pad}  <inertial{_attrs([('pos', v(b.ipos)), ('mass', f(b.mass)), inertia])}/>")
    geoms, sites, cameras = _children(b, known)
    for g in geoms:
        out.append(_geom(g, pad + "  "))
    for s in sites:
        out.append(_site(s, pad + "  "))
    for c in cameras:
        out.append(_camera(c, pad + "  "))
    for child in b.bodies:
        _body(child, depth + 1, out, known)
    out.append(f"{pad}</body>")


def _actuator(a) -> str:
    if a.trntype != mujoco.mjtTrn.mjTRN_SITE or a.dyntype not in _DYN or a.gaintype not in _GAIN:
        raise InputError(f"the MJCF writer writes site actuators with fixed, filter or user dynamics, not {a.name!r}")
    pairs = [("name", a.name), ("site", a.target), ("gear", v(a.gear)), ("ctrlrange", v(a.ctrlrange))]
    if _DYN[a.dyntype]:
        pairs.append(("dyntype", _DYN[a.dyntype]))
    if _GAIN[a.gaintype]:
        pairs.append(("gaintype", _GAIN[a.gaintype]))
    if a.dyntype != mujoco.mjtDyn.mjDYN_NONE:
        prm = np.asarray(a.dynprm, dtype=float)
        last = int(np.flatnonzero(prm)[-1]) + 1 if np.any(prm) else 1
        pairs.append(("dynprm", v(prm[:last])))
    return f"    <general{_attrs(pairs)}/>"


def _magnetic(o) -> str:
    field = tuple(o.magnetic.tolist())
    return "" if field == _DEFAULT_MAGNETIC else f' magnetic="{v(field)}"'


def write_mjcf(spec: mujoco.MjSpec, children: Mapping[str, Children] | None = None) -> str:
    """MJCF text of ``spec`` with every number exact. ``children``: body name -> the children its
    builder added (:class:`Children`), which makes the walk linear; the same text without it."""
    known = children or {}
    out: list[str] = []
    w = out.append
    w(f"<mujoco model={quoteattr(spec.modelname)}>")
    if spec.comment:
        w(f"  <!-- {escape(spec.comment).replace('--', '- -')} -->")
    c = spec.compiler
    inertia = "false" if c.inertiafromgeom == mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE else "auto"
    w(f'  <compiler angle="{"degree" if c.degree else "radian"}" inertiafromgeom="{inertia}" '
      f'autolimits="{"true" if c.autolimits else "false"}"/>')
    o = spec.option
    w(f'  <option timestep="{f(o.timestep)}" integrator="{_INTEGRATOR_NAMES[o.integrator]}" '
      f'gravity="{v(o.gravity)}" density="{f(o.density)}" viscosity="{f(o.viscosity)}"{_magnetic(o)}>')
    if o.disableflags & int(mujoco.mjtDisableBit.mjDSBL_CONTACT):
        w('    <flag contact="disable"/>')
    w("  </option>")
    vis = spec.visual.global_
    w(f'  <visual><global offwidth="{vis.offwidth}" offheight="{vis.offheight}"/></visual>')
    w("  <worldbody>")
    for light in spec.worldbody.lights:
        directional = "true" if light.type == mujoco.mjtLightType.mjLIGHT_DIRECTIONAL else "false"
        pairs = [("name", light.name), ("pos", v(light.pos)), ("dir", v(light.dir)), ("directional", directional)]
        w(f"    <light{_attrs(pairs)}/>")
    for g in spec.worldbody.geoms:
        w(_geom(g, "    "))
    for s in spec.worldbody.sites:
        w(_site(s, "    "))
    for b in spec.worldbody.bodies:
        _body(b, 2, out, known)
    w("  </worldbody>")
    if spec.numerics:
        w("  <custom>")
        for n in spec.numerics:
            data = np.asarray(n.data, dtype=float)
            extra = f' data="{v(data)}"' if data.size and np.any(data) else ""
            w(f"    <numeric{_attrs([('name', n.name)])} size=\"{int(n.size)}\"{extra}/>")
        w("  </custom>")
    if spec.nuserdata:
        w(f'  <size nuserdata="{int(spec.nuserdata)}"/>')
    if spec.actuators:
        w("  <actuator>")
        for a in spec.actuators:
            w(_actuator(a))
        w("  </actuator>")
    if spec.sensors:
        w("  <sensor>")
        for sensor in spec.sensors:
            w(_sensor(sensor))
        w("  </sensor>")
    w("</mujoco>")
    return "\n".join(out) + "\n"

