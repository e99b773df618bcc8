"""Field types shared by the airframe sections: names, the inertia tensor, propeller names."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Any

import numpy as np
from pydantic_core import core_schema

from ...util.validation import Text, _Marker, bad, fmt, kind
from .limits import MAX_INERTIA, MJ_MINVAL, NAME_PATTERN, NAME_RULE

Name = Annotated[str, Text(pattern=NAME_PATTERN, rule=NAME_RULE)]


def spawn_text(value: Any) -> Any:
    """A spawn field as the scene code reads it: None, a text ('x,y,z[,yaw_deg]' or a site name),
    or a list of 3 or 4 numbers turned into that text; anything else a field error. Shared by the
    sweep's ``spawn:`` and a vehicles file's."""
    if value is None or isinstance(value, str):
        return value
    if isinstance(value, list) and len(value) in (3, 4) and all(
        isinstance(v, int | float) and not isinstance(v, bool) for v in value
    ):
        return ",".join(repr(float(v)) for v in value)
    raise bad(f"expected a spawn pose 'x,y,z[,yaw_deg]', [x, y, z(, yaw_deg)] or a site name, got {kind(value)}")


TRIANGLE_TOLERANCE = 1e-9  # relative: principal moments this close to I1 + I2 = I3 are a flat body


def balanced(diag: np.ndarray) -> np.ndarray:
    """A diagonal inertia within TRIANGLE_TOLERANCE of I1 + I2 = I3 with the largest moment set to
    the floating-point sum of the other two, so that MuJoCo's compiler, which checks A + B >= C
    with no tolerance, takes it (a flat plate written as [1.1e-3, 1.2e-3, 2.3e-3] sums to
    2.2999999999999997e-3 in floating point)."""
    out = np.array(diag, dtype=float)
    k = int(np.argmax(out))
    others = float(np.sum(np.delete(out, k)))
    if others < out[k]:
        out[k] = others
    return out


@dataclass(frozen=True)
class InertiaTensor(_Marker):
    """[Ixx, Iyy, Izz] or a symmetric 3x3 matrix (kg m^2) about the COG, body frame; checked as
    MuJoCo's compiler checks an inertial: positive definite, principal moments >= mjMINVAL,
    and A + B >= C on the principal moments (a full tensor: also on MuJoCo's own
    eigen-decomposition, which a tensor on the edge can fail by rounding)."""

    list_depth = 1

    def what(self) -> str:
        return "a list [Ixx, Iyy, Izz] or a symmetric 3x3 matrix (kg m^2)"

    def check(self, value: Any) -> np.ndarray:
        what = "[Ixx, Iyy, Izz] or a 3x3 list of lists (kg m^2)"
        full = isinstance(value, list) and len(value) == 3 and all(isinstance(v, list) for v in value)
        rows = value if full else [value]
        n = 3 if full else 1
        if not isinstance(value, list) or len(rows) != n:
            raise bad(f"expected {what}, got {kind(value)}")
        for row in rows:
            if not isinstance(row, list) or len(row) != 3:
                length = f" of length {len(row)}" if isinstance(row, list) else ""
                raise bad(f"expected {what}, got {kind(row)}{length}")
            for v in row:
                if isinstance(v, bool) or not isinstance(v, int | float):
                    raise bad(f"expected {what}, got {kind(v)}")
                try:
                    x = float(v)
                except OverflowError:
                    raise bad(f"expected {what}, got {kind(v)}, too large for a number") from None
                if not np.isfinite(x):
                    raise bad(f"expected {what}, got a non-finite number ({v})")
        matrix = np.array(rows, dtype=float) if full else np.diag(np.array(rows[0], dtype=float))
        if np.abs(matrix).max() > MAX_INERTIA:  # first: the sums below would overflow near 1e308
            got = fmt(np.diag(matrix)) if not full else f"an entry of {fmt([np.abs(matrix).max()])[1:-1]}"
            raise bad(f"expected moments of inertia of at most {MAX_INERTIA:g} kg m^2, got {got}")
        if full:
            if not np.allclose(matrix, matrix.T, rtol=0, atol=1e-12 * max(1.0, np.abs(matrix).max())):
                raise bad("the 3x3 inertia matrix must be symmetric")
            matrix = 0.5 * (matrix + matrix.T)
        eig = np.linalg.eigvalsh(matrix)
        if eig.min() <= 0:
            raise bad(f"must be positive definite (principal moments {fmt(eig)})")
        if eig.min() < MJ_MINVAL * (10 if full else 1):
            raise bad(
                f"principal moments {fmt(eig)} kg m^2: each must be at least {MJ_MINVAL * (10 if full else 1):g} "
                "(MuJoCo's minimum inertia, mjMINVAL)"
            )
        i1, i2, i3 = eig
        if i1 + i2 < i3 - TRIANGLE_TOLERANCE * eig.max():
            raise bad(
                f"breaks the triangle inequality: principal moments {fmt(eig)} need I1 + I2 >= I3 "
                "(Ixx + Iyy >= Izz for a diagonal tensor); no rigid body has such an inertia"
            )
        if not full:
            matrix = np.diag(balanced(np.diag(matrix)))
        if full and not mujoco_accepts_inertia(matrix):
            raise bad(
                f"principal moments {fmt(eig)} lie on the edge of the triangle inequality I1 + I2 >= I3 and MuJoCo's "
                "compiler refuses the tensor by rounding; move I3 below I1 + I2 by a relative 1e-9, or give "
                "[Ixx, Iyy, Izz] in principal axes"
            )
        return matrix

    def input_schema(self) -> core_schema.CoreSchema:
        row = core_schema.list_schema(core_schema.float_schema(), min_length=3, max_length=3)
        return core_schema.union_schema(
            [row, core_schema.list_schema(row, min_length=3, max_length=3)], mode="left_to_right"
        )


def mujoco_accepts_inertia(matrix: np.ndarray) -> bool:
    """Whether MuJoCo's compiler takes this full inertia tensor (a one-body model, ~1 ms)."""
    import mujoco

    m = matrix
    values = " ".join(repr(float(v)) for v in (m[0, 0], m[1, 1], m[2, 2], m[0, 1], m[0, 2], m[1, 2]))
    xml = (
        '<mujoco><worldbody><body><freejoint/><inertial pos="0 0 0" mass="1" '
        f'fullinertia="{values}"/></body></worldbody></mujoco>'
    )
    try:
        mujoco.MjModel.from_xml_string(xml)
    except ValueError:
        return False
    return True


@dataclass(frozen=True)
class PropellerRef(_Marker):
    """A name in the propeller database (mjrotor.propulsion); returns the database's spelling.
    An unquoted ``5030_2`` read by a YAML 1.1 reader is the integer 50302: accepted too."""

    def what(self) -> str:
        return "a propeller name such as 5030_2"

    def check(self, value: Any) -> str:
        from ...propulsion.database import get_propeller
        from ...util.errors import MjrotorError

        if isinstance(value, bool) or not isinstance(value, str | int):
            raise bad(f"expected a propeller name such as 5030_2, got {kind(value)}")
        try:
            return get_propeller(value).name
        except KeyError as exc:
            raise bad(str(exc.args[0]) if exc.args else f"unknown propeller {value!r}") from None
        except MjrotorError as exc:
            raise bad(f"cannot read the propeller database: {exc}") from None

    def input_schema(self) -> core_schema.CoreSchema:
        return core_schema.str_schema()


PropellerName = Annotated[str, PropellerRef()]
