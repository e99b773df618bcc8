"""One frame of the onboard camera, colour beside depth, as a PNG (docs/images/onboard_camera.png).

Flies h6 with a 640 x 360 camera (shadows on) in the room scene from its landing pad through the
hover-and-gust scenario and writes the last frame: the colour image on the left, the depth image
on the right (near light, far dark; black: nothing within 10 m). Needs pillow (the ``shots`` extra).

    python scripts/onboard_frame.py [-o docs/images/onboard_camera.png] [--time 1.0]
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")  # before MuJoCo is imported; headless here

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CAMERA = "camera: {width: 640, height: 360, fovy: 60, rate: 10, shadows: true, position: [0.06, 0, 0.02], " \
         "orientation: [0, 12, 0]}"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-o", "--out", type=Path, default=ROOT / "docs" / "images" / "onboard_camera.png")
    ap.add_argument("--time", type=float, default=1.0, help="seconds of flight (default 1)")
    args = ap.parse_args()
    from PIL import Image

    from mjrotor.model.airframe import parse_airframe_text
    from mjrotor.scenarios.in_world import fly_in_world
    from mjrotor.world.scene import Spawn

    text = (ROOT / "airframes" / "h6.yaml").read_text(encoding="utf-8") + "\n" + CAMERA + "\n"
    af = parse_airframe_text(text, "h6_camera.yaml")
    r = fly_in_world("room", [af], [Spawn(site="spawn")], "hover_hold", duration=args.time, with_crosscheck=False)
    s = r.trajectory.streams
    rgb, depth = s["camera.rgb"][-1], s["camera.depth"][-1]
    shade = np.clip(1.0 - depth / 10.0, 0.0, 1.0)
    grey = (255 * shade).astype(np.uint8)
    both = np.concatenate([rgb, np.repeat(grey[:, :, None], 3, axis=2)], axis=1)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(both).save(args.out)
    print(f"{args.out}: frame at t = {s['camera.time'][-1]:.2f} s, {rgb.shape[1]} x {rgb.shape[0]} colour | depth "
          f"(centre {depth[depth.shape[0] // 2, depth.shape[1] // 2]:.3f} m)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
