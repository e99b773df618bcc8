"""A picture of a flight in a world at one instant, drawn by MuJoCo's own renderer (offscreen).

Flies ``--scenario`` in ``--scene`` exactly as ``mjrotor run --scene/--spawn/--vehicles`` does
(:func:`mjrotor.scenarios.in_world.fly_in_world`, no cross-check), puts every vehicle where it was
at ``--time`` and saves MuJoCo's render of the world (the scene's geoms and materials, every
vehicle's visual geoms) from a free camera as a PNG. It needs an OpenGL context without a
display: ``MUJOCO_GL=egl`` (the default here) or ``osmesa``. This is not the Rerun viewer: for a
screenshot of a recording use ``scripts/screenshot_rrd.py``.

    python scripts/render_world.py docs/images/room_formation.png --scene room --spawn 2.5,-0.5,0 \\
        --vehicles 4 --scenario step_xyz --duration 3 --time 1.8
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from mjrotor.model.airframe import load_airframe  # noqa: E402
from mjrotor.scenarios.in_world import fly_in_world, formation  # noqa: E402
from mjrotor.world.scene import default_spawn, parse_spawn  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("png", type=Path)
    ap.add_argument("--airframe", default="h6")
    ap.add_argument("--scene", default="room")
    ap.add_argument("--spawn", default=None)
    ap.add_argument("--vehicles", type=int, default=1)
    ap.add_argument("--scenario", default="hover_hold")
    ap.add_argument("--duration", type=float, default=None)
    ap.add_argument("--time", type=float, default=1.0, help="the instant drawn, s")
    ap.add_argument("--width", type=int, default=1280)
    ap.add_argument("--height", type=int, default=720)
    ap.add_argument("--azimuth", type=float, default=-135.0)
    ap.add_argument("--elevation", type=float, default=-25.0)
    ap.add_argument("--distance", type=float, default=7.0)
    ap.add_argument("--lookat", default=None, help="x,y,z (default: the vehicles' mean position at --time)")
    args = ap.parse_args()
    af = load_airframe(args.airframe)
    spawn = parse_spawn(args.spawn) if args.spawn else default_spawn(args.scene)
    r = fly_in_world(args.scene, [af] * args.vehicles, formation(args.vehicles, spawn, af), args.scenario,
                     duration=args.duration, with_crosscheck=False)
    assert r.world is not None
    world = r.world.world
    m = world.model
    d = mujoco.MjData(m)
    for slot, traj in zip(world.vehicles, r.world.trajectories, strict=True):
        i = int(np.clip(np.searchsorted(traj.time, args.time), 0, traj.n_samples - 1))
        d.qpos[slot.qposadr : slot.qposadr + 3] = traj.position[i]
        d.qpos[slot.qposadr + 3 : slot.qposadr + 7] = traj.quaternion[i]
    mujoco.mj_kinematics(m, d)  # positions only: no force model, no step
    mujoco.mj_camlight(m, d)
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    centre = np.mean([t.position[min(np.searchsorted(t.time, args.time), t.n_samples - 1)]
                      for t in r.world.trajectories], axis=0)
    cam.lookat[:] = [float(v) for v in args.lookat.split(",")] if args.lookat else centre
    cam.azimuth, cam.elevation, cam.distance = args.azimuth, args.elevation, args.distance
    m.vis.global_.offwidth = max(m.vis.global_.offwidth, args.width)
    m.vis.global_.offheight = max(m.vis.global_.offheight, args.height)
    with mujoco.Renderer(m, args.height, args.width) as renderer:
        renderer.update_scene(d, camera=cam)
        pixels = renderer.render()
    from PIL import Image

    args.png.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(pixels).save(args.png)
    events = [e.describe() for e in r.world.events if e.time_s <= args.time]
    print(f"wrote {args.png} ({args.width} x {args.height}): {args.vehicles} x {af.name} in {world.scene_name} "
          f"at t = {args.time:g} s; events so far: {len(events)}")
    for line in events:
        print(f"  {line}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
