"""Time series of a flight: state, rotor speeds, body force and torque, power, cross-check error, wind.

Every series is logged as float64 ``Scalars`` straight from the trajectory's own arrays (SI
units, angles in rad), so a reader gets back exactly what was flown. The one exception is the
cross-check error, whose values are ~1e-12: each of its two series is logged in units of a power
of ten named in the series (``position error [1e-12 m]``), because the viewer writes small tick
labels in fixed point ("0.000 000 000 005").

:func:`flight_plots` describes every plot (its series, names, colours, widths, y range and
legend corner, from :mod:`.framing`); :func:`send_plots` logs them and the blueprint makes one view
per plot. Names and colours are static ``SeriesLines`` on each entity.
"""

from __future__ import annotations

import colorsys
import math
from dataclasses import dataclass, field

import numpy as np
import rerun as rr

from ..model.airframe import Airframe
from ..types.trajectory import Trajectory
from ..util.rotations import rotation_angle_between
from . import entities as E
from .blocks import send_scalars
from .framing import PlotLayout, labelled_range, plot_layout

Color = tuple[int, ...]
XYZ_COLORS: tuple[Color, ...] = ((230, 60, 60), (40, 160, 60), (60, 110, 230))  # x red, y green, z blue
XYZ_KEY = "{} red, {} green, {} blue"
TARGET_ALPHA = 60  # the target lines: the same hue, wide and pale (0-255): a halo around the flown line
TARGET_WIDTH, FLOWN_WIDTH = 6.0, 1.5
LIMIT_COLOR: Color = (128, 128, 128)
# matplotlib's "tab10": ten hues with a contrast of >= 2 on white and on the dark background
ROTOR_PALETTE: tuple[Color, ...] = (
    (31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189),
    (140, 86, 75), (227, 119, 194), (127, 127, 127), (188, 189, 34), (23, 190, 207),
)  # fmt: skip
ROTOR_COLOR_NAMES = ("blue", "orange", "green", "red", "purple", "brown", "pink", "grey", "olive", "cyan")


def rotor_label(airframe: Airframe, i: int) -> str:
    """``ω3 rear_left CW``: the rotor's number, name (when it has one of its own) and spin."""
    rotor = airframe.rotors[i]
    name = "" if rotor.name == f"rotor{i + 1}" else f" {rotor.name}"
    return f"ω{i + 1}{name} {'CW' if rotor.spin > 0 else 'CCW'}"


def rotor_key(n: int) -> str:
    """The colour of each rotor's line, in words (the plot's legend would cover its data)."""
    if n > len(ROTOR_COLOR_NAMES):
        return f"rotors 1-{n} in hues around the colour wheel"
    return ", ".join(f"{i + 1} {ROTOR_COLOR_NAMES[i]}" for i in range(n))


@dataclass
class Series:
    """One entity of Scalars: (T, k) values with a name, colour and width per column."""

    entity: str
    values: np.ndarray
    names: list[str]
    colors: list[Color] | None = None
    widths: list[float] | None = None
    time: np.ndarray | None = None  # its own times (a sensor's samples); None: the plot's (the trajectory's)


@dataclass
class Plot:
    """One time-series view: its origin entity, its name, the series under it, its colour key
    (added to the view's name when the plot has no legend) and its layout."""

    origin: str
    title: str
    series: list[Series]
    key: str = ""  # "x red, y green, z blue"
    layout: PlotLayout = field(default_factory=lambda: PlotLayout((0.0, 1.0), None))

    @property
    def name(self) -> str:
        """The view's name: the title, with the colour key when there is no legend."""
        return f"{self.title}: {self.key}" if self.layout.legend is None and self.key else self.title



def rotor_colors(n: int, alpha: int = 255) -> list[Color]:
    """One colour per rotor: the tab10 hues, then evenly spaced hues of medium lightness."""
    out = []
    for i in range(n):
        if n <= len(ROTOR_PALETTE):
            rgb = ROTOR_PALETTE[i]
        else:
            rgb = tuple(int(255 * c) for c in colorsys.hls_to_rgb(i / n, 0.45, 0.75))
        out.append((*rgb, alpha))
    return out


def crosscheck_errors(traj: Trajectory, analytic: Trajectory) -> tuple[np.ndarray, np.ndarray]:
    """(T,) position error |xi - xi_analytic| (m) and attitude error angle (rad) against the
    analytic model's trajectory on the same commands."""
    if analytic.n_samples != traj.n_samples:
        raise ValueError(f"the analytic trajectory has {analytic.n_samples} samples, the flight {traj.n_samples}")
    pos = np.linalg.norm(traj.position - analytic.position, axis=1)
    att = rotation_angle_between(traj.quaternion, analytic.quaternion)
    return pos, att


def decade(values: np.ndarray) -> int:
    """The power of ten of the largest magnitude in ``values`` (0 when they are all zero)."""
    top = float(np.max(np.abs(values))) if np.size(values) else 0.0
    return int(math.floor(math.log10(top))) if top > 0 and math.isfinite(top) else 0


def in_decade(values: np.ndarray, unit: str) -> tuple[np.ndarray, str]:
    """``values`` in units of 10^e ``unit`` (e from :func:`decade`) and the unit's name: ``1e-12 m``."""
    e = decade(values)
    return (values / 10.0**e, f"1e{e} {unit}") if e else (values, unit)


def shaft_power(airframe: Airframe, traj: Trajectory) -> np.ndarray:
    """(T,) total shaft power sum_i d_i w_i^3 (W): Q = d w^2 (eq. 14) times w."""
    return np.sum(airframe.d[None, :] * np.abs(traj.omega) ** 3, axis=1)


def _xyz(entity: str, values: np.ndarray, names: tuple[str, str, str], unit: str) -> Series:
    return Series(entity, values, [f"{n} [{unit}]" for n in names], list(XYZ_COLORS), [FLOWN_WIDTH] * 3)


def _laid_out(
    plot: Plot, time: np.ndarray, min_span: float, y_range: tuple[float, float] | None = None, in_tab: bool = False
) -> Plot:
    values = np.concatenate([np.asarray(s.values, dtype=float).reshape(len(time), -1) for s in plot.series], axis=1)
    entries = sum(len(s.names) for s in plot.series)
    plot.layout = plot_layout(time, values, entries, min_span=min_span, y_range=y_range, make_room=in_tab)
    return plot


def xyz_plot(
    entity: str, title: str, values: np.ndarray, names: tuple[str, str, str], unit: str, time: np.ndarray,
    min_span: float, in_tab: bool = True,
) -> Plot:
    """A plot of three components in red, green and blue."""
    key = XYZ_KEY.format(*names)
    return _laid_out(Plot(entity, title, [_xyz(entity, values, names, unit)], key), time, min_span, in_tab=in_tab)


def position_plot(traj: Trajectory, target_position: np.ndarray | None) -> Plot:
    series = [_xyz(E.POSITION, traj.position, ("x", "y", "z"), "m")]
    key = "x red, y green, z blue"
    if target_position is not None:
        series.append(
            Series(
                E.POSITION_TARGET,
                np.asarray(target_position, dtype=float),
                ["x target [m]", "y target [m]", "z target [m]"],
                [(*c, TARGET_ALPHA) for c in XYZ_COLORS],
                [TARGET_WIDTH] * 3,
            )
        )
        key += "; wide pale lines: target"
    return _laid_out(Plot(E.POSITION, "position [m]", series, key), traj.time, 0.2)


def rotor_plot(airframe: Airframe, traj: Trajectory) -> Plot:
    """Actual (thick) and commanded (thin, paler) rotor speeds against ω_max, on a y axis from 0."""
    n = airframe.n_rotors
    limits = sorted({float(w) for w in airframe.omega_max})
    series = [
        Series(E.ROTOR_CMD, traj.omega_cmd, [f"{rotor_label(airframe, i)} commanded [rad/s]" for i in range(n)],
               rotor_colors(n, 150), [1.0] * n),
        Series(E.ROTOR_ACTUAL, traj.omega, [f"{rotor_label(airframe, i)} [rad/s]" for i in range(n)], rotor_colors(n),
               [2.0] * n),
        Series(E.ROTOR_LIMIT, np.tile(limits, (traj.n_samples, 1)), [f"ω_max {w:.0f} [rad/s]" for w in limits],
               [LIMIT_COLOR] * len(limits), [1.5] * len(limits)),
    ]  # fmt: skip
    key = f"{rotor_key(n)}; thick actual, thin commanded, grey ω_max"
    return _laid_out(Plot(E.ROTOR_SPEED, f"rotor speeds ω1-ω{n} [rad/s]", series, key), traj.time, 1.0,
                     y_range=rotor_range(traj, limits))


def rotor_range(traj: Trajectory, limits: list[float]) -> tuple[float, float]:
    """The rotor speeds' own range with a margin (so that their changes show), stretched to 0 or to
    ω_max when the speeds come within a fifth of either (so that saturation shows)."""
    w = np.concatenate([traj.omega.ravel(), traj.omega_cmd.ravel()])
    lo, hi = float(w.min()), float(w.max())
    top = limits[-1]
    if hi > 0.8 * top:
        hi = top
    if lo < 0.2 * top:
        lo = 0.0
    span = max(hi - lo, 0.05 * top)
    lo, hi = labelled_range(lo - 0.1 * span if lo > 0 else 0.0, hi + 0.1 * span)
    return (max(lo, 0.0), hi + max(0.0, -lo)) if lo < 0 else (lo, hi)


def crosscheck_plot(traj: Trajectory, analytic: Trajectory) -> Plot:
    pos, att = crosscheck_errors(traj, analytic)
    pos_v, pos_unit = in_decade(pos, "m")
    att_v, att_unit = in_decade(att, "rad")
    series = [
        Series(E.POSITION_ERROR, pos_v, [f"position error [{pos_unit}]"], [(200, 60, 200)], [FLOWN_WIDTH]),
        Series(E.ATTITUDE_ERROR, att_v, [f"attitude error [{att_unit}]"], [(0, 150, 150)], [FLOWN_WIDTH]),
    ]
    plot = Plot(E.CROSSCHECK, "cross-check error vs the analytic model", series,
                f"position [{pos_unit}] magenta, attitude [{att_unit}] teal")
    return _laid_out(plot, traj.time, 1e-3, in_tab=True)


def flight_plots(
    airframe: Airframe,
    traj: Trajectory,
    *,
    analytic: Trajectory | None = None,
    electrical_power: np.ndarray | None = None,
    target_position: np.ndarray | None = None,
) -> tuple[list[Plot], list[Plot]]:
    """The plots of a flight: the main ones (position, attitude, rotor speeds) and the tabbed
    ones (velocities, rates, force, torque, power, cross-check, disturbance, wind). The
    cross-check only with the analytic trajectory, the target only when a controller flew to one,
    the disturbance and the wind only when not zero."""
    t = traj.time
    main = [
        position_plot(traj, target_position),
        xyz_plot(E.EULER, "attitude (Euler angles)", traj.euler, ("φ", "θ", "ψ"), "rad", t, 0.02, in_tab=False),
        rotor_plot(airframe, traj),
    ]
    tabs = [
        xyz_plot(E.VELOCITY, "velocity (E)", traj.velocity, ("vx", "vy", "vz"), "m/s", t, 0.2),
        xyz_plot(E.VELOCITY_BODY, "velocity (B)", traj.velocity_body, ("u", "v", "w"), "m/s", t, 0.2),
        xyz_plot(E.RATES, "body rates", traj.omega_body, ("p", "q", "r"), "rad/s", t, 0.2),
        xyz_plot(E.FORCE, "body force", traj.force_body, ("Fx", "Fy", "Fz"), "N", t, 0.2),
        xyz_plot(E.TORQUE, "body torque", traj.torque_body, ("Tφ", "Tθ", "Tψ"), "N m", t, 2e-3),
    ]
    power = [Series(E.SHAFT_POWER, shaft_power(airframe, traj), ["shaft power [W]"], [(190, 140, 0)], [FLOWN_WIDTH])]
    key = "shaft amber"
    if electrical_power is not None:
        power.append(Series(E.ELECTRICAL_POWER, np.asarray(electrical_power, dtype=float), ["electrical power [W]"],
                            [(213, 94, 0)], [FLOWN_WIDTH]))  # fmt: skip
        key += ", electrical vermillion"
    tabs.append(_laid_out(Plot(E.POWER, "power [W]", power, key), t, 1.0, in_tab=True))
    if analytic is not None:
        tabs.append(crosscheck_plot(traj, analytic))
    if np.any(traj.disturbance):
        dark = [tuple(int(0.6 * c) for c in rgb) for rgb in XYZ_COLORS]
        names = ["dFx [N]", "dFy [N]", "dFz [N]", "dTx [N m]", "dTy [N m]", "dTz [N m]"]
        dist = Series(E.DISTURBANCE, traj.disturbance, names, [*XYZ_COLORS, *dark], [FLOWN_WIDTH] * 6)
        key = "force [N] x y z red green blue, torque [N m] x y z darker"
        tabs.append(_laid_out(Plot(E.DISTURBANCE, "disturbance d (eq. 9)", [dist], key), t, 1e-3))
    wind = traj.wind
    if wind is not None and np.any(wind):
        tabs.append(xyz_plot(E.WIND, "wind (E)", np.asarray(wind, dtype=float), ("wx", "wy", "wz"), "m/s", t, 0.5))
    return main, tabs


def send_plots(rec: rr.RecordingStream, time: np.ndarray, plots: list[Plot]) -> None:
    """Log every series of ``plots``: names, colours and widths static, values on ``sim_time``."""
    for plot in plots:
        for s in plot.series:
            rec.log(s.entity, rr.SeriesLines(names=s.names, colors=s.colors, widths=s.widths), static=True)
            send_scalars(rec, s.entity, time if s.time is None else s.time, s.values)

