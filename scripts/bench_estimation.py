"""The cost of flying on an estimate, and of the onboard camera (issue 14).

Flies the h6 figure-eight (closed loop, 8 s at 1 kHz, no cross-check) three ways in one process,
best of ``--repeat`` each (interleaved):

* on the truth, no sensors (the baseline);
* with the IMU, barometer, magnetometer and GPS sampled (``--sensors gps``), still on the truth;
* with those sensors and the error-state EKF in the loop (``--estimator ekf``);

and prints each wall time, the ratio baseline / EKF flight (the issue's target: >= 0.5x) and the
estimation errors. Then renders the onboard camera in the room scene (colour and depth, shadows
off and on) and prints its cost per frame.

    python scripts/bench_estimation.py [--repeat 3] [--frames 50]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
os.environ.setdefault("MUJOCO_GL", "egl")  # before MuJoCo is imported; headless here

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
from benchutil import best_of, load_average, verdict  # noqa: E402

import mjrotor  # noqa: E402
from mjrotor.scenarios.flight import fly  # noqa: E402
from mjrotor.sensors.presets import with_sensors  # noqa: E402

TARGET = 0.5
SCENARIO = "figure8"


def flight_times(repeat: int) -> None:
    h6 = mjrotor.load_airframe("h6")
    gps = with_sensors(h6, "gps")
    runs = {
        "truth, no sensors": (h6, "truth"),
        "truth, IMU + baro + mag + GPS sampled": (gps, "truth"),
        "EKF on IMU + baro + mag + GPS": (gps, "ekf"),
    }
    times = {label: float("inf") for label in runs}
    last = {}
    for _ in range(repeat):  # interleaved: a load that comes and goes touches every variant alike
        for label, (af, est) in runs.items():
            t0 = time.perf_counter()
            last[label] = fly(af, SCENARIO, with_crosscheck=False, estimator=est, seed=0)
            times[label] = min(times[label], time.perf_counter() - t0)
    for label in runs:
        steps = last[label].trajectory.n_samples - 1
        print(f"{label:<40} {times[label]:.3f} s  ({steps / times[label]:,.0f} steps/s)")
    base, ekf = times["truth, no sensors"], times["EKF on IMU + baro + mag + GPS"]
    m = last["EKF on IMU + baro + mag + GPS"].metrics
    print(f"  EKF flight: attitude RMSE {m['est_attitude_rmse_deg']:.3f} deg, horizontal RMSE "
          f"{m['est_horizontal_rmse_m']:.3f} m, position RMSE {m['est_position_rmse_m']:.3f} m, tracking RMSE "
          f"{m['rmse_position_m']:.3f} m")
    print(f"speed with the EKF in the loop / on the truth: {verdict(base / ekf, TARGET)}")


def camera_cost(frames: int) -> None:
    from mjrotor.model.airframe import parse_airframe_text
    from mjrotor.model.mounts import CAMERA_NAME
    from mjrotor.physics.engine import STATE_SPEC, MujocoEngine
    from mjrotor.sensors.camera import OnboardCamera, gl_backend
    from mjrotor.world.compose import compose
    from mjrotor.world.scene import Pose

    text = (Path(mjrotor.__file__).resolve().parents[1] / "airframes" / "h6.yaml").read_text(encoding="utf-8")
    print(f"camera, room scene, MUJOCO_GL={gl_backend()} ({load_average()}):")
    for size, shadows in (((160, 120), False), ((160, 120), True), ((640, 480), False)):
        cam = f"camera: {{width: {size[0]}, height: {size[1]}, shadows: {str(shadows).lower()}}}"
        af = parse_airframe_text(text + "\n" + cam + "\n", "h6_camera.yaml")
        world = compose("room", [af], [Pose((0.0, 0.0, 1.0), 0.3)])
        engine = MujocoEngine(world)
        prefix = world.vehicles[0].prefix
        camera = OnboardCamera(af, world.model, engine.dt, camera_name=prefix + CAMERA_NAME)
        rest = mujoco.MjData(world.model)  # the vehicle where it was attached, 1 m up, turned 0.3 rad
        row = np.empty(mujoco.mj_stateSize(world.model, STATE_SPEC))
        mujoco.mj_getState(world.model, rest, row, STATE_SPEC)
        camera.pose(row)
        camera.frame()  # the first frame compiles the shaders
        per = best_of(3, lambda camera=camera, row=row: [camera.pose(row) or camera.frame() for _ in range(frames)])
        camera.close()
        print(f"  {size[0]} x {size[1]} colour + depth, shadows {'on ' if shadows else 'off'}: "
              f"{per / frames * 1e3:.1f} ms per frame (best of 3 x {frames} frames)")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--frames", type=int, default=50)
    args = ap.parse_args()
    print(f"h6 {SCENARIO}, closed loop, no cross-check, best of {args.repeat} ({load_average()}):")
    flight_times(args.repeat)
    camera_cost(args.frames)
    return 0


if __name__ == "__main__":
    sys.exit(main())
