"""Saturating control allocation: Omega = Gamma^+ u (eq. 20) within [0, w_max^2], any N.

The pseudo-inverse of the controllable rows of Gamma_B (eq. 16) is computed once, when the
allocator is built or a rotor fails (PX4's ControlAllocationPseudoInverse). Saturation is handled
by sequential desaturation, after PX4's ControlAllocationSequentialDesaturation:

1. Omega = P u. If every rotor is inside its box, that is the answer: the pseudo-inverse exactly.
2. Otherwise mix thrust, roll and pitch alone with the pseudo-inverse P_top of those three rows
   (yaw left free); slide along P_top's thrust column to pull saturated rotors back (thrust
   yields, roll/pitch are kept), then along its roll and pitch columns (only if thrust alone
   could not).
3. Then each lower-priority control in turn - Fx, Fy (fully actuated frames only), yaw last -
   is set to its demand along the direction that changes it and none of the controls above it
   (d_j = N Gamma_j^T / (Gamma_j N Gamma_j^T), N the projector onto the null space of the rows
   above), and desaturated along that same direction: yaw gives way first.
4. Clip to the box and report the control actually achieved, Gamma Omega.

Step 2 differs from PX4, whose roll and pitch columns come from the full pseudo-inverse and so
hold yaw at its demand while they slide. Leaving yaw free there is what keeps a hexarotor with a
failed rotor (PNPNPN spins: hover only with the opposite rotor at 0, Du et al. 2015) upright: it
keeps roll and pitch and yields yaw. (Unsaturated, steps 2-3 would give P u again in exact arithmetic.)

Each slide is PX4's: the gain that removes the worst saturation on both sides (k_min + k_max of
the per-rotor gains), applied, then half the gain recomputed, applied again. Rotor entries of a
column below 20 % of its largest are not used to desaturate (large gains otherwise).

Batch: ``u`` of shape (B, 6) gives Omega (B, N), each vehicle saturating on its own, in one call.
The compiled cascade's allocator (:func:`mjrotor.control.inner.allocate`, one vehicle) runs the
same operations in the same order on the numbers built here, so both give identical numbers.

After a rotor failure (:meth:`Allocator.fail`) its column is removed and P rebuilt; where the
rotors left cannot set Fz, Tphi, Ttheta and Tpsi independently, :class:`~mjrotor.util.errors.ControlError`
names the controls that are lost (rank and controls from :func:`mjrotor.model.cas.independent_rows`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.airframe import Airframe
from ..model.cas import ROW_LABELS, ROW_NAMES, cas_matrix, independent_rows, matrix_rank
from ..util.errors import ControlError, InputError

FZ, TPHI, TTHETA, TPSI, FX, FY = 2, 3, 4, 5, 0, 1
REQUIRED = (FZ, TPHI, TTHETA, TPSI)  # what a flat frame needs to hold a position
WEAK_ENTRY = 0.2  # PX4: ignore rotors whose share of a column is below this fraction


@dataclass(frozen=True)
class AllocationResult:
    """Omega (..., N) within the box, the control it gives (..., 6), and which calls saturated."""

    omega2: np.ndarray
    achieved: np.ndarray
    saturated: np.ndarray  # (...,) bool


class Allocator:
    """Sequential-desaturation allocator for one airframe's CAS matrix (see module docstring)."""

    def __init__(self, gamma: np.ndarray, omega2_max: np.ndarray, *, name: str = "airframe") -> None:
        gamma = np.asarray(gamma, dtype=float)
        if gamma.ndim != 2 or gamma.shape[0] != 6:
            raise InputError(f"Gamma_B must be 6 x N, got shape {gamma.shape}")
        self.name = name
        self.gamma = gamma
        self.n_rotors = gamma.shape[1]
        self.omega2_max = np.broadcast_to(np.asarray(omega2_max, dtype=float), (self.n_rotors,)).copy()
        self.failed: tuple[int, ...] = ()
        self._build()

    @classmethod
    def for_airframe(cls, airframe: Airframe) -> Allocator:
        return cls(cas_matrix(airframe), airframe.omega_max**2, name=airframe.name)

    # -- building -------------------------------------------------------------------------------
    def _build(self) -> None:
        active = tuple(i for i in range(self.n_rotors) if i not in self.failed)
        if not active:
            raise ControlError(f"{self.name}: every rotor has failed")
        sub = self.gamma[:, list(active)]
        rows = independent_rows(sub)
        self.active = active
        self.rank = matrix_rank(sub)
        self.rows = rows
        self.lost = tuple(ROW_NAMES[r] for r in REQUIRED if r not in rows)
        mix = np.zeros((len(active), 6))
        if rows:
            mix[:, list(rows)] = np.linalg.pinv(sub[list(rows)])
        self.mix = mix  # P: (n_active, 6), zero columns for rows that cannot be set
        self.gamma_active = sub
        self.box_max = self.omega2_max[list(active)]
        n = len(active)
        top = [j for j in (FZ, TPHI, TTHETA) if j in rows]
        top_mix = np.zeros((n, 6))
        if top:
            top_mix[:, top] = np.linalg.pinv(sub[top])
        self.top_mix = top_mix  # P_top: the top rows alone, lower ones free
        # per lower-priority control: the direction that moves it and none of the rows above it
        later, above = [], list(top)
        for j in (FX, FY, TPSI):
            if j not in rows:
                continue
            null = np.eye(n) - (np.linalg.pinv(sub[above]) @ sub[above] if above else 0.0)
            g = null @ sub[j]
            later.append((j, sub[j].copy(), g / float(sub[j] @ g)))
            above.append(j)
        self._top = top
        self._later = later
        # the directions each slide moves along: P_top's columns, then each d_j
        slides = {j: top_mix[:, j] for j in top} | {j: d for j, _, d in later}
        self._dirs = slides
        self._inv = {j: _reciprocals(d) for j, d in slides.items()}

    def fail(self, rotor: int) -> None:
        """Remove rotor ``rotor`` (0-based) and rebuild P. Raises ControlError if controls are lost."""
        if not 0 <= rotor < self.n_rotors:
            raise InputError(f"{self.name} has rotors 1..{self.n_rotors}; no rotor {rotor + 1}")
        if rotor not in self.failed:
            self.failed = tuple(sorted(self.failed + (rotor,)))
            self._build()
        self.require_control()

    def require_control(self) -> None:
        if self.lost:
            raise ControlError(self.loss_message())

    def loss_message(self) -> str:
        kept = ", ".join(ROW_NAMES[r] for r in self.rows) or "none"
        lost = ", ".join(ROW_LABELS[name] for name in self.lost)
        if self.failed:
            out = ", ".join(str(i + 1) for i in self.failed)
            who = f"{self.name} with rotor{'s' if len(self.failed) > 1 else ''} {out} failed cannot be controlled: " \
                  f"the {len(self.active)} rotors left"
        else:
            who = f"{self.name} cannot be controlled: its {len(self.active)} rotors"
        return (
            f"{who} cannot set {lost} (CAS matrix rank {self.rank}; independent controls left: {kept}); "
            "it cannot hold a position"
        )

    # -- allocating, a batch ----------------------------------------------------------------------
    def allocate(
        self, u: np.ndarray, lower: np.ndarray | None = None, upper: np.ndarray | None = None
    ) -> AllocationResult:
        """Omega for u (6,) or (B, 6) within [lower, upper] (default [0, w_max^2]); failed rotors get 0.

        ``lower``/``upper`` are (N,) or (B, N) over all rotors (failed ones ignored)."""
        u = np.asarray(u, dtype=float)
        single = u.ndim == 1
        u2 = np.atleast_2d(u)
        if u2.shape[-1] != 6 or u2.ndim != 2:
            raise InputError(f"u must be (6,) or (B, 6), got shape {u.shape}")
        B = u2.shape[0]
        idx = list(self.active)
        shape = (B, len(idx))
        lo = np.zeros(shape) if lower is None else np.broadcast_to(np.asarray(lower, float)[..., idx], shape)
        hi = self.box_max if upper is None else np.asarray(upper, float)[..., idx]
        hi = np.broadcast_to(hi, shape)
        om, sat = self.allocate_active(u2, lo, hi)
        full = np.zeros((B, self.n_rotors))
        full[:, idx] = om
        achieved = om @ self.gamma_active.T
        if single:
            return AllocationResult(full[0], achieved[0], sat[0])
        return AllocationResult(full, achieved, sat)

    def allocate_active(
        self, u: np.ndarray, lo: np.ndarray | None = None, hi: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """The batch core: u (B, 6), box (B, n_active) (None: [0, w_max^2]) -> (Omega of the active
        rotors (B, n_active), saturated (B,))."""
        B, n = u.shape[0], len(self.active)
        lo_t = None if lo is None else np.ascontiguousarray(np.broadcast_to(lo, (B, n)).T)
        hi_t = None if hi is None else np.ascontiguousarray(np.broadcast_to(hi, (B, n)).T)
        om_t, sat = self.allocate_t(np.ascontiguousarray(u.T), lo_t, hi_t)
        return om_t.T, sat

    def allocate_t(
        self, u_t: np.ndarray, lo_t: np.ndarray | None = None, hi_t: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """The same on transposed arrays, rotor-major: u_t (6, B), box (n_active, B) -> (n_active, B).

        Rotor-major keeps every per-rotor row contiguous and every reduction over rotors fast
        (numpy reduces a short inner axis some 20x slower than a leading one)."""
        lo = 0.0 if lo_t is None else lo_t
        hi = self.box_max[:, None] if hi_t is None else hi_t
        om = None
        for j in self.rows:
            term = self.mix[:, j, None] * u_t[j]
            om = term if om is None else om + term
        if om is None:
            om = np.zeros((len(self.active), u_t.shape[1]))
        ok = np.logical_and.reduce((om >= lo) & (om <= hi), axis=0)
        if ok.all():
            return om, ~ok
        bad = np.flatnonzero(~ok)  # desaturate only the vehicles that need it
        pick = lambda box: box if np.ndim(box) == 0 or box.shape[1] == 1 else box[:, bad]  # noqa: E731
        om[:, bad] = self._sequential(u_t[:, bad], pick(lo), pick(hi))
        return om, ~ok

    def _sequential(self, u: np.ndarray, lo, hi) -> np.ndarray:
        """Steps 2-4 of the module docstring, rotor-major: u (6, b) -> Omega (n_active, b)."""
        seq = None
        for j in self._top:
            term = self.top_mix[:, j, None] * u[j]
            seq = term if seq is None else seq + term
        if seq is None:
            seq = np.zeros((len(self.active), u.shape[1]))
        for j in self._top:
            seq = self._slide(seq, j, lo, hi)
        for j, row, d in self._later:
            have = None
            for i in range(len(row)):
                term = seq[i] * row[i]
                have = term if have is None else have + term
            seq = seq + (u[j] - have) * d[:, None]
            seq = self._slide(seq, j, lo, hi)
        return np.minimum(np.maximum(seq, lo), hi)

    def _gain(self, om: np.ndarray, j: int, lo, hi) -> np.ndarray:
        excess = np.minimum(om - lo, 0.0) + np.maximum(om - hi, 0.0)
        k = -excess * self._inv[j][:, None]
        return np.minimum(np.minimum.reduce(k, axis=0), 0.0) + np.maximum(np.maximum.reduce(k, axis=0), 0.0)

    def _slide(self, om: np.ndarray, j: int, lo, hi) -> np.ndarray:
        col = self._dirs[j][:, None]
        om = om + self._gain(om, j, lo, hi) * col
        return om + (0.5 * self._gain(om, j, lo, hi)) * col


def _reciprocals(direction: np.ndarray) -> np.ndarray:
    """1 / entry for the entries a slide may use (|entry| >= WEAK_ENTRY of the largest), else 0."""
    out = np.zeros_like(direction)
    big = np.abs(direction) >= WEAK_ENTRY * np.max(np.abs(direction))
    out[big] = 1.0 / direction[big]
    return out
