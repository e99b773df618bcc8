"""Collision geometry of an airframe: the landing gear, and which drawn parts collide.

The vehicle touches the world with its landing gear (the airframe's ``landing_gear`` section:
legs, skids or points), its hub and arms, and its rotor discs (so that a rotor strike is a
contact). Every collision part is massless: the model's inertial is the airframe's, explicit,
and MuJoCo infers nothing from geoms (``inertiafromgeom="false"``).

Defaults from the frame (``arm`` = the largest horizontal distance of a rotor from the COG):
feet ``0.6 arm`` out, evenly spaced in azimuth between ``count`` directions, ``height`` a quarter
of the arm below the lowest drawn part (motor, disc, hub), tube and foot radius ``0.04 arm``
(at least 3 mm); skids run along body x with a half length equal to the spread.
"""

from __future__ import annotations

import math

import numpy as np

from ..util.errors import AirframeError
from .airframe import Airframe
from .geometry import FRAME_RGBA, Part, vehicle_parts

GEAR_RGBA = (0.3, 0.3, 0.33, 1.0)
HUB_HALF_HEIGHT = 0.012  # m: the hub box of mjrotor.model.geometry (the struts start below it)
COLLIDING_PARTS = ("hub", "arm", "disc")  # drawn parts that also collide (motors and the nose do not)
# what a contact of a vehicle's part means (events): the gear stands, a disc is a rotor strike
ROLE_GEAR, ROLE_ROTOR, ROLE_FRAME = "gear", "rotor", "frame"


def frame_arm(airframe: Airframe) -> float:
    pos = airframe.positions
    arm = float(np.max(np.linalg.norm(pos[:, :2], axis=1))) if len(pos) else 0.1
    return arm if arm > 0 else 0.1


def lowest_point(part: Part) -> float:
    """The lowest z of a drawn part (body frame)."""
    az = float(abs(part.axis[2]))
    side = math.sqrt(max(0.0, 1.0 - az * az))
    if part.kind == "box":
        return float(part.pos[2] - part.size[2])
    if part.kind == "sphere":
        return float(part.pos[2] - part.size[0])
    if part.kind == "cylinder":
        return float(part.pos[2] - az * part.size[1] - side * part.size[0])
    return float(part.pos[2] - az * part.half_length - part.size[0])  # capsule


def frame_bottom(airframe: Airframe, parts: list[Part] | None = None) -> float:
    """The lowest z (body frame) of the drawn frame (``parts``, default the airframe's): hub, arms,
    motors, discs."""
    return min(lowest_point(p) for p in (vehicle_parts(airframe) if parts is None else parts))


def part_role(name: str) -> str:
    """gear, rotor (a disc: a strike) or frame, from a vehicle geom's name."""
    if name.startswith("gear_"):
        return ROLE_GEAR
    if name.startswith("disc"):
        return ROLE_ROTOR
    return ROLE_FRAME


def _capsule(name: str, a: np.ndarray, b: np.ndarray, radius: float) -> Part:
    d = b - a
    length = float(np.linalg.norm(d))
    return Part(name, "capsule", (radius,), 0.5 * (a + b), d / length, GEAR_RGBA, half_length=0.5 * length)


def _sphere(name: str, centre: np.ndarray, radius: float) -> Part:
    return Part(name, "sphere", (radius,), centre, np.array([0.0, 0.0, 1.0]), GEAR_RGBA)


def gear_dimensions(airframe: Airframe, parts: list[Part] | None = None) -> dict[str, float]:
    """height, spread, length, radius of the airframe's landing gear (given or from the frame,
    ``parts`` its drawn parts if the caller has them), checked: the feet below every part of the
    frame, a foot within the height."""
    g = airframe.landing_gear
    arm = frame_arm(airframe)
    bottom = frame_bottom(airframe, parts)
    radius = g.radius if g.radius is not None else max(0.04 * arm, 0.003)
    height = g.height if g.height is not None else -bottom + 0.25 * arm
    spread = g.spread if g.spread is not None else 0.6 * arm
    length = g.length if g.length is not None else spread
    where = airframe.source
    if height <= -bottom:
        raise AirframeError(
            f"expected a height (m, COG to the bottom of the feet) above {-bottom:.6g} m, the frame's lowest part "
            f"(z = {bottom:.6g} m), got {height:g}",
            source=where, path="landing_gear.height",
        )
    if 2.0 * radius >= height:
        raise AirframeError(
            f"expected a radius below half the gear's height ({0.5 * height:.6g} m), got {radius:g}",
            source=where, path="landing_gear.radius",
        )
    return {"height": height, "spread": spread, "length": length, "radius": radius}


STANDING_DEPTH_M = 1e-5  # the feet of a vehicle placed on the ground sink this far (MuJoCo then sees the contact)


def standing_height(airframe: Airframe, ground: float = 0.0) -> float:
    """The COG's height of the vehicle standing level on its gear on a ground at ``ground``: the
    feet ``STANDING_DEPTH_M`` into it, about where the contact settles (~1e-5 m on the shipped
    airframes), so that the contact exists from the first state."""
    return ground + gear_dimensions(airframe)["height"] - STANDING_DEPTH_M


def gear_parts(airframe: Airframe, parts: list[Part] | None = None) -> list[Part]:
    """The landing gear's parts (body frame); its lowest points lie at z = -height."""
    g = airframe.landing_gear
    dims = gear_dimensions(airframe, parts)
    h, s, r, length = dims["height"], dims["spread"], dims["radius"], dims["length"]
    zf = -h + r  # centre height of a foot (its bottom at -h)
    top = -HUB_HALF_HEIGHT
    out: list[Part] = []
    if g.type == "skids":
        for k, side in enumerate((1.0, -1.0)):
            a, b = np.array([-length, side * s, zf]), np.array([length, side * s, zf])
            out.append(_capsule(f"gear_skid{k + 1}", a, b, r))
            for j, x in enumerate((-0.5 * length, 0.5 * length)):
                # a strut ends on the tube's top (its cap inside the tube): the skids alone meet the
                # ground (a strut down to the tube's centre line touched it too, at the skid's place)
                strut_top = np.array([x, side * 0.3 * s, top])
                out.append(_capsule(f"gear_strut{2 * k + j + 1}", strut_top, np.array([x, side * s, zf + r]), r))
        return out
    for k in range(g.count):
        az = 2.0 * math.pi * (k + 0.5) / g.count
        c, sn = math.cos(az), math.sin(az)
        foot = np.array([s * c, s * sn, zf])
        if g.type == "legs":
            out.append(_capsule(f"gear_leg{k + 1}", np.array([0.3 * s * c, 0.3 * s * sn, top]), foot, r))
        else:
            out.append(_sphere(f"gear_foot{k + 1}", foot, r))
    return out


def collision_parts(airframe: Airframe) -> list[Part]:
    """Every part of the vehicle that collides: the gear, the hub, the arms and the discs."""
    drawn = [p for p in vehicle_parts(airframe) if p.name.rstrip("0123456789") in COLLIDING_PARTS]
    return gear_parts(airframe) + drawn


def lowest_collision_point(airframe: Airframe) -> float:
    """The lowest z (body frame, the vehicle level) of its collision geometry: the bottom of its
    landing gear (``-height``: the gear's feet lie below every part of the frame)."""
    return min(lowest_point(p) for p in collision_parts(airframe))


def is_colliding(part: Part) -> bool:
    return part.name.startswith("gear_") or part.name.rstrip("0123456789") in COLLIDING_PARTS


__all__ = [
    "FRAME_RGBA",
    "ROLE_FRAME",
    "ROLE_GEAR",
    "ROLE_ROTOR",
    "collision_parts",
    "frame_bottom",
    "gear_dimensions",
    "gear_parts",
    "is_colliding",
    "lowest_collision_point",
    "part_role",
    "standing_height",
]
