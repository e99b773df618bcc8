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
from ..util.validation import FieldProblem, suggest, validate
from ..util.yamlio import LineMap, SpecError, excerpt, line_of, read_yaml_file
from .dbschema import PropellerDatabaseSpec, PropellerEntrySpec

INCH = 0.0254  # m
NAME_RE = re.compile(r"^(\d)(\d)(\d)(\d)_(\d+)(_BN)?$", re.IGNORECASE)
ENTRY_KEYS = tuple(PropellerEntrySpec.model_fields)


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
        shown = excerpt(repr(name))  # a message quotes at most a short excerpt
        if isinstance(name, int) and not isinstance(name, bool):  # what an unquoted name did to it
            shown = f"{name} (YAML reads an unquoted name with '_' as a number: quote it, e.g. \"5030_2\")"
        raise KeyError(
            f"unknown propeller {shown}{suggest(str(name), self.names())}; "
            f"known propellers: {', '.join(self.names())} ({self.path})"
        )


def _fail(path: Path, exc: SpecError | FieldProblem, lines: LineMap | None = None) -> InputError:
    line = exc.line if exc.line is not None else line_of(lines or {}, exc.path)
    where = str(path) + (f":{line}" if line else "")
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
        return _parse(path, validate(PropellerDatabaseSpec, data))
    except FieldProblem as exc:
        raise _fail(path, exc, lines) from None


def load_database(path: str | os.PathLike | None = None) -> PropellerDatabase:
    """The propeller database (cached); InputError naming file, line and field if it is bad."""
    return _load(Path(path) if path is not None else database_path())


def _parse(path: Path, spec: PropellerDatabaseSpec) -> PropellerDatabase:
    citations = dict(spec.citations)
    scaling = BladeScaling(tuple(spec.blade_scaling.ratios), _citation(spec.blade_scaling.citation, citations,
                                                                         "blade_scaling.citation"))
    out: dict[str, Propeller] = {}
    for name in spec.propellers:
        _entry(name, spec.propellers, out, spec.air_density, citations, scaling, ())
    return PropellerDatabase(path, spec.air_density, {name: out[name] for name in spec.propellers}, scaling)


def _citation(key: str | None, citations: dict[str, str], where: str) -> str:
    if key is None:
        raise FieldProblem("missing; expected a string", where)
    if key not in citations:
        known = ", ".join(citations)
        raise FieldProblem(f"unknown citation {key!r}{suggest(key, list(citations))}; known: {known}", where)
    return citations[key]


def _entry(
    name: str,
    raw: dict[str, PropellerEntrySpec],
    out: dict[str, Propeller],
    rho: float,
    citations: dict[str, str],
    scaling: BladeScaling,
    chain: tuple[str, ...],
) -> Propeller:
    if name in out:
        return out[name]
    f = raw[name]
    where = f"propellers.{name}"
    if name in chain:
        raise FieldProblem(f"circular scaled_from: {' -> '.join(chain + (name,))}", f"{where}.scaled_from")
    if f.scaled_from is not None:
        for key in ("ct", "cp", "diameter_in", "stands_in_for", "method", "quality", "citation"):
            if getattr(f, key) is not None:
                raise FieldProblem(
                    f"a blade-count scaled entry takes {key} from its scaled_from entry; remove it", f"{where}.{key}"
                )
        base_name = f.scaled_from
        if base_name not in raw:
            raise FieldProblem(
                f"unknown propeller {base_name!r}{suggest(base_name, list(raw))}", f"{where}.scaled_from"
            )
        base = _entry(base_name, raw, out, rho, citations, scaling, chain + (name,))
        ct_r, cp_r = scaling.ratio(f.blades, base.blades)
        pitch = f.pitch_in if f.pitch_in is not None else base.pitch / INCH
        prop = Propeller(
            name=name,
            diameter=base.diameter,
            pitch=pitch * INCH,
            blades=f.blades,
            ct=base.ct * ct_r,
            cp=base.cp * cp_r,
            air_density=rho,
            stands_in_for=f"{base.stands_in_for}, scaled from {base.blades} to {f.blades} blades",
            method=f"blade-count scaling of {base_name} ({base.method})",
            quality=f"derived by blade-count scaling ({base.quality} base)",
            citation=f"{base.citation}; {scaling.citation}",
            notes=f.notes,
            scaled_from=base_name,
            ct_ratio=ct_r,
            cp_ratio=cp_r,
        )
    else:
        required = {
            "diameter_in": "a positive number (in, of the measured propeller)",
            "pitch_in": "a positive number (in)",
            "ct": "a positive number (static thrust coefficient)",
            "cp": "a positive number (static power coefficient)",
            "stands_in_for": "a string",
            "method": "a string",
            "quality": "a string",
        }
        for key, what in required.items():
            if getattr(f, key) is None:
                raise FieldProblem(f"missing; expected {what}", f"{where}.{key}")
        assert f.diameter_in is not None and f.pitch_in is not None and f.ct is not None and f.cp is not None
        prop = Propeller(
            name=name,
            diameter=f.diameter_in * INCH,
            pitch=f.pitch_in * INCH,
            blades=f.blades,
            ct=f.ct,
            cp=f.cp,
            air_density=rho,
            stands_in_for=f.stands_in_for or "",
            method=f.method or "",
            quality=f.quality or "",
            citation=_citation(f.citation, citations, f"{where}.citation"),
            notes=f.notes,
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
