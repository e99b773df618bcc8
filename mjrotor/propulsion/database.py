"""The propeller database (``assets/propellers.yaml``): static C_T, C_P and hence b, d.

Every propeller of the paper's Table 1 is there with its provenance: which measured or published
propeller it stands in for, the method and the citation. Conventions:
n in rev/s, T = C_T rho n^2 D^4 = b w^2 (eq. 13), Q = P / w = d w^2 (eq. 14), so

    b = C_T rho D^4 / (4 pi^2),    d = C_P rho D^5 / (8 pi^3).

Entries with ``scaled_from`` are derived by blade-count scaling of a 2-blade entry (see
:func:`blade_ratio`). ``MJROTOR_PROPELLERS`` may point at another database file.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from ..util.errors import InputError
from ..util.suggest import suggest
from ..util.yamlio import Fields, LineMap, SpecError, read_yaml_file

INCH = 0.0254  # m
NAME_RE = re.compile(r"^(\d)(\d)(\d)(\d)_(\d+)(_BN)?$", re.IGNORECASE)
ENTRY_KEYS = (
    "diameter_in",
    "pitch_in",
    "blades",
    "ct",
    "cp",
    "stands_in_for",
    "method",
    "quality",
    "citation",
    "notes",
    "scaled_from",
)


@dataclass(frozen=True)
class Propeller:
    """One database entry. ``diameter`` is that of the propeller the data were measured on."""

    name: str
    diameter: float  # m
    pitch: float  # m
    blades: int
    ct: float  # static thrust coefficient, T = C_T rho n^2 D^4
    cp: float  # static power coefficient, P = C_P rho n^3 D^5
    air_density: float  # kg/m^3 the coefficients are turned into b, d with
    stands_in_for: str
    method: str
    quality: str
    citation: str
    notes: str = ""
    scaled_from: str | None = None  # the 2-blade entry it was blade-count scaled from
    ct_ratio: float = 1.0  # scaling applied (1 when not scaled)
    cp_ratio: float = 1.0

    @property
    def b(self) -> float:
        """Thrust coefficient b (N s^2), T = b w^2 (eq. 13)."""
        return float(thrust_coefficient_b(self.ct, self.diameter, self.air_density))

    @property
    def d(self) -> float:
        """Drag-torque coefficient d (N m s^2), Q = d w^2 (eq. 14)."""
        return float(drag_coefficient_d(self.cp, self.diameter, self.air_density))

    @property
    def figure_of_merit(self) -> float:
        """Static figure of merit FM = sqrt(2/pi) C_T^1.5 / C_P."""
        return math.sqrt(2.0 / math.pi) * self.ct**1.5 / self.cp

    @property
    def nominal(self) -> tuple[float, float, int] | None:
        """(diameter_in, pitch_in, blades) read from the paper's label xxyy_w[_BN]."""
        m = NAME_RE.match(self.name)
        if not m:
            return None
        return float(m[1]) + 0.1 * float(m[2]), float(m[3]) + 0.1 * float(m[4]), int(m[5])

    @property
    def derived_by_scaling(self) -> bool:
        return self.scaled_from is not None

    def describe(self) -> str:
        how = (
            f"blade-count scaled from {self.scaled_from} (C_T x{self.ct_ratio:.4f}, C_P x{self.cp_ratio:.4f})"
            if self.scaled_from
            else f"{self.stands_in_for}; {self.method}"
        )
        return (
            f"{self.name}: D {self.diameter / INCH:.2f} in, pitch {self.pitch / INCH:.2f} in, {self.blades} blades, "
            f"C_T {self.ct:.4f}, C_P {self.cp:.4f}, b {self.b:.4e} N s^2, d {self.d:.4e} N m s^2, "
            f"FM {self.figure_of_merit:.3f} [{self.quality}] - {how}"
        )


def thrust_coefficient_b(ct: float | np.ndarray, diameter: float, rho: float) -> float | np.ndarray:
    """b = C_T rho D^4 / (4 pi^2) (N s^2) for T = b w^2 with w in rad/s."""
    return ct * rho * diameter**4 / (4.0 * math.pi**2)


def drag_coefficient_d(cp: float | np.ndarray, diameter: float, rho: float) -> float | np.ndarray:
    """d = C_P rho D^5 / (8 pi^3) (N m s^2) for Q = d w^2 with w in rad/s."""
    return cp * rho * diameter**5 / (8.0 * math.pi**3)


def database_path() -> Path:
    env = os.environ.get("MJROTOR_PROPELLERS")
    if env:
        return Path(env)
    package = Path(__file__).resolve().parents[1]
    repo = package.parent / "assets" / "propellers.yaml"  # a source checkout (pip install -e)
    return repo if repo.is_file() else package / "data" / "assets" / "propellers.yaml"  # a wheel


@dataclass(frozen=True)
class BladeScaling:
    """C_T and C_P ratios of n-blade props against the 2-blade prop of the same family."""

    rows: tuple[tuple[str, int, float, float], ...]  # family, blades, ct ratio, cp ratio
    citation: str

    def exponents(self) -> tuple[float, float]:
        """k_T, k_P of ratio = (blades/2)^k, least squares in log space through the origin."""
        x = np.log([r[1] / 2.0 for r in self.rows])
        kt = float(x @ np.log([r[2] for r in self.rows]) / (x @ x))
        kp = float(x @ np.log([r[3] for r in self.rows]) / (x @ x))
        return kt, kp

    def ratio(self, blades: int, from_blades: int = 2) -> tuple[float, float]:
        """(C_T ratio, C_P ratio) of ``blades`` against ``from_blades`` blades."""
        return tuple(a / b for a, b in zip(self._vs2(blades), self._vs2(from_blades), strict=True))  # type: ignore[return-value]

    def _vs2(self, blades: int) -> tuple[float, float]:
        if blades == 2:
            return 1.0, 1.0
        tab = [r for r in self.rows if r[1] == blades]
        if tab:
            return float(np.mean([r[2] for r in tab])), float(np.mean([r[3] for r in tab]))
        kt, kp = self.exponents()
        return (blades / 2.0) ** kt, (blades / 2.0) ** kp


@dataclass(frozen=True)
class PropellerDatabase:
    path: Path
    air_density: float
    propellers: dict[str, Propeller]
    scaling: BladeScaling

    def names(self) -> list[str]:
        return list(self.propellers)

    def get(self, name: str | int) -> Propeller:
        """The entry of that name (case-insensitive); KeyError with the known names if none.

        An integer is matched against the names without underscores: YAML 1.1 reads an unquoted
        ``5030_2`` as the integer 50302.
        """
        if isinstance(name, str) and name in self.propellers:
            return self.propellers[name]
        for key, prop in self.propellers.items():
            if key.lower() == str(name).lower():
                return prop
        if isinstance(name, int) and not isinstance(name, bool):
            hits = [p for k, p in self.propellers.items() if k.replace("_", "") == str(name)]
            if len(hits) == 1:
                return hits[0]
        shown = repr(name)
        if isinstance(name, int) and not isinstance(name, bool):  # what an unquoted name did to it
            shown = f"{name} (YAML reads an unquoted name with '_' as a number: quote it, e.g. \"5030_2\")"
        raise KeyError(
            f"unknown propeller {shown}{suggest(str(name), self.names())}; "
            f"known propellers: {', '.join(self.names())} ({self.path})"
        )


def _fail(path: Path, exc: SpecError) -> InputError:
    where = str(path) + (f":{exc.line}" if exc.line else "")
    field = f" {exc.path}:" if exc.path else ""
    return InputError(f"{where}:{field} {exc.message}")


@lru_cache(maxsize=8)
def _load(path: Path) -> PropellerDatabase:
    try:
        data, lines = read_yaml_file(path)
    except OSError as exc:
        raise InputError(f"{path}: cannot read the propeller database: {exc.strerror}") from None
    except SpecError as exc:
        raise _fail(path, exc) from None
    try:
        return _parse(path, data, lines)
    except SpecError as exc:
        raise _fail(path, exc) from None


def load_database(path: str | os.PathLike | None = None) -> PropellerDatabase:
    """The propeller database (cached); InputError naming file, line and field if it is bad."""
    return _load(Path(path) if path is not None else database_path())


def _parse(path: Path, data: object, lines: LineMap) -> PropellerDatabase:
    top = Fields(data, "", lines, what="a mapping with air_density, citations, blade_scaling, propellers")
    top.done(("air_density", "citations", "blade_scaling", "propellers"))
    rho = top.number("air_density", required=True, positive=True, unit="kg/m^3")
    assert rho is not None
    cites = Fields(top.require("citations", "a mapping of citation keys to text"), "citations", lines)
    citations = {str(k): cites.string(str(k), required=True) or "" for k in cites.data}
    scaling = _scaling(top, citations)
    props_f = Fields(top.require("propellers", "a mapping of propeller names to entries"), "propellers", lines)
    raw: dict[str, Fields] = {}
    for name in props_f.data:
        f = Fields(props_f.data[name], props_f.child(str(name)), lines, what="a propeller entry")
        f.done(ENTRY_KEYS)
        raw[str(name)] = f
    out: dict[str, Propeller] = {}
    for name in raw:
        _entry(name, raw, out, rho, citations, scaling, ())
    return PropellerDatabase(path, rho, {name: out[name] for name in raw}, scaling)


def _scaling(top: Fields, citations: dict[str, str]) -> BladeScaling:
    f = Fields(top.require("blade_scaling", "a mapping with citation and ratios"), "blade_scaling", top.lines)
    f.done(("citation", "ratios"))
    cite = _citation(f, citations)
    rows = f.require("ratios", "a list of [family, blades, ct_ratio, cp_ratio]")
    if not isinstance(rows, list) or not rows:
        raise f.error("ratios", "expected a non-empty list of [family, blades, ct_ratio, cp_ratio]")
    out = []
    for i, row in enumerate(rows):
        ok = isinstance(row, list) and len(row) == 4 and isinstance(row[0], str) and isinstance(row[1], int)
        ok = ok and all(isinstance(v, (int, float)) and not isinstance(v, bool) and v > 0 for v in row[2:])
        if not ok or row[1] < 3:
            raise f.error(f"ratios[{i}]", f"expected [family, blades >= 3, ct_ratio > 0, cp_ratio > 0], got {row!r}")
        out.append((row[0], int(row[1]), float(row[2]), float(row[3])))
    return BladeScaling(tuple(out), cite)


def _citation(f: Fields, citations: dict[str, str]) -> str:
    key = f.string("citation", required=True) or ""
    if key not in citations:
        known = ", ".join(citations)
        raise f.error("citation", f"unknown citation {key!r}{suggest(key, list(citations))}; known: {known}")
    return citations[key]


def _entry(
    name: str,
    raw: dict[str, Fields],
    out: dict[str, Propeller],
    rho: float,
    citations: dict[str, str],
    scaling: BladeScaling,
    chain: tuple[str, ...],
) -> Propeller:
    if name in out:
        return out[name]
    f = raw[name]
    if name in chain:
        raise f.error("scaled_from", f"circular scaled_from: {' -> '.join(chain + (name,))}")
    blades_raw = f.require("blades", "a whole number of blades >= 2")
    if isinstance(blades_raw, bool) or not isinstance(blades_raw, int) or blades_raw < 2:
        raise f.error("blades", f"expected a whole number of blades >= 2, got {blades_raw!r}")
    notes = f.string("notes", "") or ""
    if f.has("scaled_from"):
        for key in ("ct", "cp", "diameter_in", "stands_in_for", "method", "quality", "citation"):
            if f.has(key):
                raise f.error(key, f"a blade-count scaled entry takes {key} from its scaled_from entry; remove it")
        base_name = f.string("scaled_from") or ""
        if base_name not in raw:
            raise f.error("scaled_from", f"unknown propeller {base_name!r}{suggest(base_name, list(raw))}")
        base = _entry(base_name, raw, out, rho, citations, scaling, chain + (name,))
        ct_r, cp_r = scaling.ratio(blades_raw, base.blades)
        pitch = f.number("pitch_in", base.pitch / INCH, positive=True, unit="in")
        assert pitch is not None
        prop = Propeller(
            name=name,
            diameter=base.diameter,
            pitch=pitch * INCH,
            blades=blades_raw,
            ct=base.ct * ct_r,
            cp=base.cp * cp_r,
            air_density=rho,
            stands_in_for=f"{base.stands_in_for}, scaled from {base.blades} to {blades_raw} blades",
            method=f"blade-count scaling of {base_name} ({base.method})",
            quality=f"derived by blade-count scaling ({base.quality} base)",
            citation=f"{base.citation}; {scaling.citation}",
            notes=notes,
            scaled_from=base_name,
            ct_ratio=ct_r,
            cp_ratio=cp_r,
        )
    else:
        d_in = f.number("diameter_in", required=True, positive=True, unit="in, of the measured propeller")
        pitch = f.number("pitch_in", required=True, positive=True, unit="in")
        ct = f.number("ct", required=True, positive=True, unit="static thrust coefficient")
        cp = f.number("cp", required=True, positive=True, unit="static power coefficient")
        assert d_in is not None and pitch is not None and ct is not None and cp is not None
        prop = Propeller(
            name=name,
            diameter=d_in * INCH,
            pitch=pitch * INCH,
            blades=blades_raw,
            ct=ct,
            cp=cp,
            air_density=rho,
            stands_in_for=f.string("stands_in_for", required=True) or "",
            method=f.string("method", required=True) or "",
            quality=f.string("quality", required=True) or "",
            citation=_citation(f, citations),
            notes=notes,
        )
    out[name] = prop
    return prop


def get_propeller(name: str | int) -> Propeller:
    """The database entry of ``name``; KeyError listing the known names (with a suggestion)."""
    return load_database().get(name)


def propeller_names() -> list[str]:
    return load_database().names()


def propeller_coefficients(name: str) -> tuple[float, float]:
    """(b, d) of a named propeller, in N s^2 and N m s^2 (eqs. 13-14). KeyError if unknown."""
    prop = get_propeller(name)
    return prop.b, prop.d
