"""Named flat layouts: motor order, azimuth and spin, following PX4 (identical to ArduPilot).

Each entry lists, in PX4 motor order, ``(angle_frd_deg, spin, level)``: the azimuth in degrees
measured clockwise from the nose as PX4 and ArduPilot write it, the spin seen from above, and
``top``/``bottom``/``mid`` for coaxial pairs. The paper's azimuth (eq. 12) is counter-clockwise
in the FLU body frame, so chi_i = -angle_frd (PX4's geometry files, summarised with their sources in
``tests/data/px4_layouts.md``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

CW, CCW = "cw", "ccw"


@dataclass(frozen=True)
class LayoutRotor:
    name: str
    angle_frd_deg: float
    spin: str
    level: str = "mid"  # "top", "bottom" or "mid" (not coaxial)

    @property
    def chi_rad(self) -> float:
        """Azimuth chi_i of eq. (12): counter-clockwise from +x in the FLU body frame."""
        return math.radians(-self.angle_frd_deg)

    def unit_xy(self) -> tuple[float, float]:
        """(cos chi, sin chi), exact at multiples of 90 deg and mirror-symmetric elsewhere."""
        return cos_sin_deg(-self.angle_frd_deg)


def cos_sin_deg(angle_deg: float) -> tuple[float, float]:
    """cos and sin of an angle in degrees, reduced to the first octant first so that symmetric
    rotor positions are exactly symmetric (cos 90 deg is 0, not 6e-17)."""
    a = angle_deg % 360.0
    quadrant, r = divmod(a, 90.0)
    if r == 45.0:
        c = s = math.sqrt(0.5)
    elif r > 45.0:  # use the complement for accuracy and symmetry
        s, c = math.cos(math.radians(90.0 - r)), math.sin(math.radians(90.0 - r))
    else:
        c, s = math.cos(math.radians(r)), math.sin(math.radians(r))
    for _ in range(int(quadrant)):
        c, s = -s, c
    return c + 0.0, s + 0.0


def _r(name: str, angle: float, spin: str, level: str = "mid") -> LayoutRotor:
    return LayoutRotor(name, angle, spin, level)


LAYOUTS: dict[str, tuple[LayoutRotor, ...]] = {
    "quad_x": (
        _r("front_right", 45, CCW),
        _r("rear_left", -135, CCW),
        _r("front_left", -45, CW),
        _r("rear_right", 135, CW),
    ),
    "quad_plus": (
        _r("right", 90, CCW),
        _r("left", -90, CCW),
        _r("front", 0, CW),
        _r("rear", 180, CW),
    ),
    "hex_x": (
        _r("mid_right", 90, CW),
        _r("mid_left", -90, CCW),
        _r("front_left", -30, CW),
        _r("rear_right", 150, CCW),
        _r("front_right", 30, CCW),
        _r("rear_left", -150, CW),
    ),
    "hex_plus": (
        _r("front", 0, CW),
        _r("rear", 180, CCW),
        _r("rear_left", -120, CW),
        _r("front_right", 60, CCW),
        _r("front_left", -60, CCW),
        _r("rear_right", 120, CW),
    ),
    "octa_x": (
        _r("front_right", 22.5, CW),
        _r("rear_left", -157.5, CW),
        _r("mid_front_right", 67.5, CCW),
        _r("rear_right", 157.5, CCW),
        _r("front_left", -22.5, CCW),
        _r("mid_rear_left", -112.5, CCW),
        _r("mid_front_left", -67.5, CW),
        _r("mid_rear_right", 112.5, CW),
    ),
    "octa_plus": (
        _r("front", 0, CW),
        _r("rear", 180, CW),
        _r("front_right", 45, CCW),
        _r("rear_right", 135, CCW),
        _r("front_left", -45, CCW),
        _r("rear_left", -135, CCW),
        _r("left", -90, CW),
        _r("right", 90, CW),
    ),
    "hex_cox": (
        _r("front_right_top", 60, CW, "top"),
        _r("front_right_bottom", 60, CCW, "bottom"),
        _r("rear_top", 180, CW, "top"),
        _r("rear_bottom", 180, CCW, "bottom"),
        _r("front_left_top", -60, CW, "top"),
        _r("front_left_bottom", -60, CCW, "bottom"),
    ),
    "octa_cox": (
        _r("front_right_top", 45, CCW, "top"),
        _r("front_left_top", -45, CW, "top"),
        _r("rear_left_top", -135, CCW, "top"),
        _r("rear_right_top", 135, CW, "top"),
        _r("front_left_bottom", -45, CCW, "bottom"),
        _r("front_right_bottom", 45, CW, "bottom"),
        _r("rear_right_bottom", 135, CCW, "bottom"),
        _r("rear_left_bottom", -135, CW, "bottom"),
    ),
}

ALIASES: dict[str, str] = {"x4": "quad_x", "h6": "hex_x", "o8": "octa_x", "y6": "hex_cox", "x8": "octa_cox"}

COAXIAL = frozenset({"hex_cox", "octa_cox"})


def resolve_layout(name: str) -> str | None:
    """Canonical layout name for a name or alias (case-insensitive), or None."""
    key = name.strip().lower()
    key = ALIASES.get(key, key)
    return key if key in LAYOUTS else None


def layout_names() -> list[str]:
    return list(LAYOUTS) + [f"{a} (= {c})" for a, c in ALIASES.items()]
