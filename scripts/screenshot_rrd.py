"""Screenshot a recording in a headless Rerun viewer (no display needed), to check what it shows.

    python scripts/screenshot_rrd.py runs/h6_demo.rrd shot.png --time 4.3

Starts ``rerun --headless`` (needs a Vulkan driver; on Debian ``apt-get install
mesa-vulkan-drivers`` gives the llvmpipe software one), opens the file with the blueprint stored in
it, moves the ``sim_time`` cursor to ``--time`` and saves the whole viewer window. The viewer's
settings go to a temporary folder, so a blueprint cached from an earlier file cannot interfere.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def screenshot(rrd: Path, png: Path, t: float, port: int, size: str) -> None:
    import rerun.experimental as rx

    rerun = Path(sys.executable).with_name("rerun")
    with tempfile.TemporaryDirectory() as home:
        env = dict(os.environ, XDG_CONFIG_HOME=f"{home}/cfg", XDG_DATA_HOME=f"{home}/data", XDG_CACHE_HOME=home)
        cmd = [str(rerun), "--headless", "--port", str(port), "--window-size", size, "--hide-welcome-screen"]
        viewer = subprocess.Popen(
            cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True
        )
        try:
            client = None
            for _ in range(150):
                try:
                    client = rx.ViewerClient(f"rerun+http://127.0.0.1:{port}/proxy")
                    client.get_state()
                    break
                except Exception:  # not up yet
                    client = None
                    time.sleep(0.2)
            if client is None:
                raise SystemExit("the headless viewer did not start")
            client.open(str(rrd.resolve()))
            time.sleep(3.0)  # load the file
            client.set_time("sim_time", duration=t, play_state="paused")
            time.sleep(2.0)
            client.save_screenshot(str(png))
        finally:
            os.killpg(viewer.pid, signal.SIGTERM)  # the wrapper and the viewer it started
            viewer.wait(10)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("rrd", type=Path)
    p.add_argument("png", type=Path)
    p.add_argument("--time", type=float, default=1.0, help="sim_time of the screenshot, s")
    p.add_argument("--port", type=int, default=9877)
    p.add_argument("--size", default="1600x1000")
    args = p.parse_args()
    screenshot(args.rrd, args.png, args.time, args.port, args.size)
    print(args.png)
    return 0


if __name__ == "__main__":
    sys.exit(main())
