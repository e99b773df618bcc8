"""The EKF's errors on the h6 figure-eight over many seeds (issue 14: attitude RMSE <= 1 deg).

For each seed, flies the figure-eight (8 s, no cross-check) on the EKF with a sensor set
(``gps``: IMU, GPS, barometer, magnetometer; ``mocap``: IMU and motion capture) and prints the
attitude RMSE split into tilt and heading (the rotation error in the world frame: its horizontal
part and its vertical part), the horizontal and velocity RMSEs, then the range and the count of
seeds over 1 deg. A table of one seed is a draw; this is the distribution docs/sensors.md quotes.

    python scripts/ekf_seeds.py [--sensors gps] [--seeds 0-19]
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

import mjrotor
from mjrotor.estimation.errors import truth_at
from mjrotor.scenarios.flight import fly
from mjrotor.sensors.presets import PRESETS, with_sensors
from mjrotor.util.rotations import quat_multiply, quat_to_matrix


def seeds_of(text: str) -> list[int]:
    """``0-19`` or ``0,3,5`` as a list of seeds; SystemExit with a one-line message otherwise."""
    try:
        if "-" in text:
            a, b = (int(x) for x in text.split("-", 1))
            out = list(range(a, b + 1))
        else:
            out = [int(x) for x in text.split(",")]
    except ValueError:
        raise SystemExit(f"error: --seeds: expected FIRST-LAST or a comma-separated list of whole numbers, "
                         f"got {text!r}") from None
    if not out or min(out) < 0:
        raise SystemExit(f"error: --seeds: expected seeds >= 0 (at least one), got {text!r}")
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sensors", default="gps", choices=sorted(PRESETS))
    ap.add_argument("--seeds", default="0-19")
    args = ap.parse_args(argv)
    seeds = seeds_of(args.seeds)
    af = with_sensors(mjrotor.load_airframe("h6"), args.sensors)
    rms = lambda x: float(np.sqrt(np.mean(x**2)))  # noqa: E731
    att = []
    print("seed  attitude_deg  tilt_deg  heading_deg  horizontal_m  velocity_m_s")
    for seed in seeds:
        r = fly(af, "figure8", with_crosscheck=False, estimator="ekf", seed=seed)
        tr, s = r.trajectory, r.trajectory.streams
        i = truth_at(tr, s["estimate.time"])
        conj = tr.quaternion[i] * np.array([1.0, -1.0, -1.0, -1.0])
        d = quat_multiply(conj, s["estimate.quaternion"])
        d = d * np.sign(d[:, :1])
        world = np.einsum("nij,nj->ni", quat_to_matrix(tr.quaternion[i]), 2.0 * d[:, 1:])  # small angles
        m = r.metrics
        att.append(m["est_attitude_rmse_deg"])
        print(f"{seed:4d}  {att[-1]:12.3f}  {rms(np.degrees(np.linalg.norm(world[:, :2], axis=1))):8.3f}  "
              f"{rms(np.degrees(world[:, 2])):11.3f}  {m['est_horizontal_rmse_m']:12.3f}  "
              f"{m['est_velocity_rmse_m_s']:12.3f}", flush=True)
    a = np.array(att)
    print(f"attitude RMSE over {a.size} seeds: {a.min():.3f}-{a.max():.3f} deg, median {np.median(a):.3f}; "
          f"{int((a > 1.0).sum())} over 1 deg")
    return 0


if __name__ == "__main__":
    sys.exit(main())
