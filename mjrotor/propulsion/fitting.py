"""Thrust-stand fitting: b (eq. 13) and d (eq. 14) by least squares through the origin.

    T = b w^2  =>  b = sum T w^2 / sum w^4          (eq. 13)
    Q = d w^2  =>  d = sum Q w^2 / sum w^4          (eq. 14, from torque)
    P = d w^3  =>  d = sum P w^3 / sum w^6          (eq. 14 with P = Q w, from shaft power or C_P)

R^2 is the centred coefficient of determination 1 - SS_res / sum (y - mean y)^2 (the uncentred
one of a fit through the origin is inflated). Efficiency in g/W against thrust is reported in
thrust bands, from electrical power (where the file has it) and from shaft power.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..util.errors import InputError
from .powertrain import GRAM_FORCE
from .standdata import StandSeries

NICE_BANDS_GF = (5.0, 10.0, 20.0, 25.0, 50.0, 100.0, 200.0, 250.0, 500.0, 1000.0, 2000.0, 5000.0)


def slope_through_origin(x: np.ndarray, y: np.ndarray) -> float:
    """Least-squares k of y = k x (no intercept): sum x y / sum x^2."""
    return float(np.dot(x, y) / np.dot(x, x))


def r_squared(y: np.ndarray, y_fit: np.ndarray) -> float:
    """Centred R^2 = 1 - SS_res / SS_tot (NaN when y is constant)."""
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    if ss_tot == 0.0:
        return math.nan
    return 1.0 - float(np.sum((y - y_fit) ** 2)) / ss_tot


@dataclass(frozen=True)
class EfficiencyBand:
    thrust_lo_gf: float
    thrust_hi_gf: float
    grams_per_watt: float  # mean over the band's points
    n_points: int


@dataclass(frozen=True)
class Fit:
    prop: str
    n_points: int
    b: float  # N s^2
    r2: float  # of thrust
    residual_rms: float  # N
    residual_max: float  # N, largest |residual|
    omega_range: tuple[float, float]  # rad/s
    thrust_range: tuple[float, float]  # N
    d: float | None = None  # N m s^2
    d_from: str | None = None  # "torque" | "shaft power" | "C_P"
    r2_d: float | None = None
    n_points_d: int = 0
    diameter: float | None = None  # m
    air_density: float = 1.225
    electrical: tuple[EfficiencyBand, ...] = field(default_factory=tuple)
    mechanical: tuple[EfficiencyBand, ...] = field(default_factory=tuple)

    @property
    def ct(self) -> float | None:
        """Static C_T = 4 pi^2 b / (rho D^4), when the diameter is known."""
        if self.diameter is None:
            return None
        return 4.0 * math.pi**2 * self.b / (self.air_density * self.diameter**4)

    @property
    def cp(self) -> float | None:
        """Static C_P = 8 pi^3 d / (rho D^5), when d and the diameter are known."""
        if self.diameter is None or self.d is None:
            return None
        return 8.0 * math.pi**3 * self.d / (self.air_density * self.diameter**5)

    def to_dict(self) -> dict[str, Any]:
        def bands(items: tuple[EfficiencyBand, ...]) -> list[dict[str, Any]]:
            return [
                {"thrust_gf": [e.thrust_lo_gf, e.thrust_hi_gf], "g_per_w": e.grams_per_watt, "n_points": e.n_points}
                for e in items
            ]

        return {
            "prop": self.prop,
            "b": self.b,
            "d": self.d,
            "r2": self.r2,
            "n_points": self.n_points,
            "r2_d": self.r2_d,
            "d_from": self.d_from,
            "n_points_d": self.n_points_d,
            "residual_rms_n": self.residual_rms,
            "residual_max_n": self.residual_max,
            "omega_range_rad_s": list(self.omega_range),
            "thrust_range_n": list(self.thrust_range),
            "diameter_m": self.diameter,
            "ct": self.ct,
            "cp": self.cp,
            "efficiency_electrical": bands(self.electrical),
            "efficiency_shaft": bands(self.mechanical),
            "null_reasons": {
                key: "the fitted quantity is constant over the data (R^2 is undefined)"
                for key, value in (("r2", self.r2), ("r2_d", self.r2_d))
                if value is not None and not math.isfinite(value)
            },
        }

    def describe(self) -> str:
        w0, w1 = self.omega_range
        t0, t1 = self.thrust_range
        lines = [
            f"{self.prop}: {self.n_points} points, omega {w0:.0f}-{w1:.0f} rad/s ({w0 * 30 / math.pi:.0f}-"
            f"{w1 * 30 / math.pi:.0f} rpm), thrust {t0:.3f}-{t1:.3f} N "
            f"({t0 / GRAM_FORCE:.0f}-{t1 / GRAM_FORCE:.0f} gf)",
            f"  b = {self.b:.5e} N s^2 (eq. 13), R^2 {self.r2:.5f}, residuals rms {self.residual_rms:.4f} N "
            f"({self.residual_rms / GRAM_FORCE:.1f} gf), max |residual| {self.residual_max:.4f} N",
        ]
        if self.ct is not None:
            lines[-1] += f", C_T {self.ct:.4f} (D {self.diameter / 0.0254:.2f} in)"  # type: ignore[operator]
        if self.d is None:
            lines.append("  d: no torque, shaft-power or C_P column")
        else:
            line = (
                f"  d = {self.d:.5e} N m s^2 (eq. 14, from {self.d_from}, {self.n_points_d} points), "
                f"R^2 {self.r2_d:.5f}"
            )
            if self.cp is not None:
                line += f", C_P {self.cp:.4f}"
            lines.append(line)
        for label, items in (("electrical", self.electrical), ("shaft", self.mechanical)):
            if items:
                text = "; ".join(
                    f"{e.thrust_lo_gf:.0f}-{e.thrust_hi_gf:.0f} gf {e.grams_per_watt:.2f} (n {e.n_points})"
                    for e in items
                )
                lines.append(f"  {label} efficiency g/W by thrust: {text}")
        return "\n".join(lines)


def _band_width(max_gf: float) -> float:
    for w in NICE_BANDS_GF:
        if max_gf / w <= 8:
            return w
    return NICE_BANDS_GF[-1]


def efficiency_bands(thrust: np.ndarray, power: np.ndarray) -> tuple[EfficiencyBand, ...]:
    """Mean g/W in thrust bands of a round width (3-8 bands), points with power > 0 only."""
    ok = np.isfinite(power) & (power > 0) & np.isfinite(thrust)
    if not np.any(ok):
        return ()
    gf = thrust[ok] / GRAM_FORCE
    gpw = gf / power[ok]
    width = _band_width(float(gf.max()))
    idx = np.floor(np.clip(gf, 0, None) / width).astype(int)
    out = []
    for k in np.unique(idx):
        sel = idx == k
        out.append(EfficiencyBand(k * width, (k + 1) * width, float(gpw[sel].mean()), int(sel.sum())))
    return tuple(out)


def fit_series(series: StandSeries) -> Fit:
    """Fit b (eq. 13) and, where torque or shaft power is known, d (eq. 14) through the origin."""
    w, t = series.omega, series.thrust
    x = w**2
    b = slope_through_origin(x, t)
    if not (math.isfinite(b) and b > 0):
        raise InputError(
            f"{series.prop}: the thrust fits b = {b:.6g} N s^2, not a positive number (thrust must grow with the "
            f"speed: the data's thrust runs from {float(t.min()):.6g} to {float(t.max()):.6g} N)"
        )
    res = t - b * x
    d = r2_d = None
    n_d = 0
    if series.shaft_power is not None:
        ok = np.isfinite(series.shaft_power)
        n_d = int(ok.sum())
        if n_d >= 2:
            if series.torque is not None:  # Q = d w^2
                q = series.torque[ok]
                d = slope_through_origin(w[ok] ** 2, q)
                r2_d = r_squared(q, d * w[ok] ** 2)
            else:  # P = d w^3
                p = series.shaft_power[ok]
                d = slope_through_origin(w[ok] ** 3, p)
                r2_d = r_squared(p, d * w[ok] ** 3)
    return Fit(
        prop=series.prop,
        n_points=series.n_points,
        b=b,
        r2=r_squared(t, b * x),
        residual_rms=float(np.sqrt(np.mean(res**2))),
        residual_max=float(np.max(np.abs(res))),
        omega_range=(float(w.min()), float(w.max())),
        thrust_range=(float(t.min()), float(t.max())),
        d=d,
        d_from=series.shaft_power_from if d is not None else None,
        r2_d=r2_d,
        n_points_d=n_d if d is not None else 0,
        diameter=series.diameter,
        air_density=series.air_density,
        electrical=() if series.elec_power is None else efficiency_bands(t, series.elec_power),
        mechanical=() if series.shaft_power is None else efficiency_bands(t, series.shaft_power),
    )
