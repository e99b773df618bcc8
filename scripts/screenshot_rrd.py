"""Screenshot a recording in the Rerun viewer without a display: the native viewer or the web viewer.

    python scripts/screenshot_rrd.py runs/h6_mission.rrd shot.png --time 7              # native (dark)
    python scripts/screenshot_rrd.py runs/h6_mission.rrd web.png --time 7 --viewer web  # web, light theme

The file opens with the blueprint stored in it, the ``sim_time`` cursor is moved to ``--time`` and
paused, and the whole viewer window is saved as a PNG. The viewers' settings go to a temporary
folder, so nothing cached from an earlier file interferes and nothing is written to your home.

``--viewer native`` starts ``rerun --headless`` and drives it with
``rerun.experimental.ViewerClient`` (a few seconds). It needs a Vulkan driver: on Debian
``apt-get install mesa-vulkan-drivers`` gives the llvmpipe software one.

``--viewer web`` serves the file with ``rerun --serve-web`` and opens it in headless Chromium through
playwright (``pip install playwright``, or ``pip install -e ".[shots]"``; the browser is the system's
``chromium``, e.g. ``apt-get install chromium``, or ``--chromium PATH``; ~20 s). ``--theme`` picks the
browser's colour scheme, which the web viewer follows. The web viewer cannot be driven through
an API here, so the script pauses playback and types the time into the time panel's field: that
needs the default window layout (time panel at the bottom, as the recordings' blueprint has it).

When the viewer cannot start (no render context, no browser ...) the script says so in one
line, with the viewer's own message, and exits 1.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.parse
from collections.abc import Iterator
from pathlib import Path

ANSI = re.compile(r"\x1b\[[0-9;]*m")
PLAYING_BLUE = (24, 106, 221)  # the web viewer's play button while playing (light theme)
WEB_LOAD_S = 90.0  # the longest wait for the web viewer to show the recording
NOTICE_S = 6.0  # the headless viewer shows "Headless viewer running at WxH" for its first seconds


class ShotError(Exception):
    """The viewer could not make the screenshot; the message is one line for the user."""


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def viewer_message(log: Path) -> str:
    """The viewer's own explanation from its log: a panic's message, else its last error or warning."""
    try:
        lines = [ANSI.sub("", line).strip() for line in log.read_text(errors="replace").splitlines()]
    except OSError:
        return ""
    for line in lines:
        m = re.search(r"panicked at '([^']+)'", line) or re.search(r"panicked at .*?:\s*(.+)$", line)
        if m:
            return m.group(1)
    for level in ("ERROR", "WARN"):
        found = [line for line in lines if f" {level} " in f" {line} "]
        if found:
            return found[-1].split(f"{level} ", 1)[-1]
    return ""


@contextlib.contextmanager
def rerun_process(args: list[str], home: Path, log: Path) -> Iterator[subprocess.Popen]:
    """``rerun ARGS`` with its settings in ``home`` and its output in ``log``; stopped on exit."""
    exe = shutil.which("rerun", path=str(Path(sys.executable).parent)) or shutil.which("rerun")
    if exe is None:
        raise ShotError("no `rerun` command found (it comes with the rerun-sdk package)")
    env = dict(os.environ, XDG_CONFIG_HOME=str(home / "cfg"), XDG_DATA_HOME=str(home / "data"),
               XDG_CACHE_HOME=str(home / "cache"))  # fmt: skip
    with open(log, "wb") as out:
        proc = subprocess.Popen([exe, *args], env=env, stdout=out, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        yield proc
    finally:
        if proc.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGTERM)  # the wrapper and the viewer it started
            try:
                proc.wait(10)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait(10)


def stopped(proc: subprocess.Popen, log: Path, what: str) -> ShotError:
    message = viewer_message(log) or "no message"
    hint = ""
    if "render context" in message or "adapter" in message.lower():
        hint = " (it needs a Vulkan driver; on Debian: apt-get install mesa-vulkan-drivers)"
    code = proc.poll()
    status = f"exit status {code}" if code is not None else "still running"
    return ShotError(f"{what} ({status}): {message}{hint}")


def native_screenshot(rrd: Path, png: Path, t: float, size: str, timeout: float, settle: float = NOTICE_S) -> None:
    import rerun.experimental as rx

    port = free_port()
    with tempfile.TemporaryDirectory() as tmp:
        home, log = Path(tmp), Path(tmp) / "viewer.log"
        args = ["--headless", "--port", str(port), "--bind", "127.0.0.1", "--window-size", size,
                "--hide-welcome-screen"]  # fmt: skip
        with rerun_process(args, home, log) as proc:
            started = time.monotonic()
            deadline = started + timeout
            client = None
            while client is None:
                if proc.poll() is not None:
                    raise stopped(proc, log, "the headless Rerun viewer stopped")
                if time.monotonic() > deadline:
                    raise stopped(proc, log, f"the headless Rerun viewer did not answer within {timeout:g} s")
                try:
                    client = rx.ViewerClient(f"rerun+http://127.0.0.1:{port}/proxy")
                    client.get_state()
                except ConnectionError:
                    client = None
                    time.sleep(0.2)
            try:
                client.open(str(rrd.resolve()))
                while True:  # until the file is loaded
                    state = client.get_state()
                    if state.recordings and not state.loading:
                        break
                    if time.monotonic() > deadline:
                        raise ShotError(f"the viewer did not finish loading {rrd} within {timeout:g} s")
                    time.sleep(0.2)
                client.set_time("sim_time", duration=t, play_state="paused")
                time.sleep(1.5)  # a few frames at the new time
                time.sleep(max(0.0, started + settle - time.monotonic()))  # the viewer's start notice is gone
                client.save_screenshot(str(png.resolve()))
            except ConnectionError as exc:
                raise stopped(proc, log, f"the headless Rerun viewer failed ({exc.__class__.__name__})") from None


def web_screenshot(rrd: Path, png: Path, t: float, size: str, theme: str, chromium: str | None, timeout: float) -> None:
    try:
        from playwright.sync_api import Error as PlaywrightError
        from playwright.sync_api import sync_playwright
    except ImportError:
        raise ShotError("--viewer web needs playwright: pip install playwright (the browser is the system's "
                        "chromium)") from None  # fmt: skip
    from PIL import Image

    browser_path = chromium or shutil.which("chromium") or shutil.which("chromium-browser")
    if browser_path is None:
        raise ShotError("--viewer web needs Chromium: apt-get install chromium, or give --chromium PATH")
    width, height = (int(v) for v in size.lower().split("x"))
    web_port, grpc_port = free_port(), free_port()
    with tempfile.TemporaryDirectory() as tmp:
        home, log = Path(tmp), Path(tmp) / "server.log"
        args = [str(rrd.resolve()), "--serve-web", "--bind", "127.0.0.1", "--web-viewer-port", str(web_port),
                "--port", str(grpc_port)]  # fmt: skip
        with rerun_process(args, home, log) as proc:
            deadline = time.monotonic() + timeout
            while "Hosting a web-viewer" not in ANSI.sub("", log.read_text(errors="replace")):
                if proc.poll() is not None:
                    raise stopped(proc, log, "rerun --serve-web stopped")
                if time.monotonic() > deadline:
                    raise stopped(proc, log, f"rerun --serve-web did not start within {timeout:g} s")
                time.sleep(0.2)
            inner = f"rerun+http://127.0.0.1:{grpc_port}/proxy"
            url = f"http://127.0.0.1:{web_port}/?url={urllib.parse.quote(inner, safe='')}"
            try:
                with sync_playwright() as pw:
                    browser = pw.chromium.launch(
                        executable_path=browser_path,
                        args=["--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist"],
                    )
                    page = browser.new_page(viewport={"width": width, "height": height}, color_scheme=theme)
                    page.goto(url)
                    button, field = (25, height - 15), (width - 100, height - 15)

                    def pixel(at: tuple[int, int]) -> tuple[int, ...]:
                        return Image.open(io.BytesIO(page.screenshot())).convert("RGB").getpixel(at)

                    load_until = time.monotonic() + min(timeout, WEB_LOAD_S)
                    background = pixel(button)
                    while pixel(button) == background:  # the time panel appears once the recording is open
                        if time.monotonic() > load_until:
                            raise ShotError(f"the web viewer did not show {rrd} within {min(timeout, WEB_LOAD_S):g} s")
                        time.sleep(1.0)
                    time.sleep(3.0)  # let it load the rest of the file
                    if max(abs(a - b) for a, b in zip(pixel(button), PLAYING_BLUE, strict=True)) < 40:
                        page.mouse.click(*button)  # pause
                        time.sleep(0.5)
                    page.mouse.dblclick(*field)
                    page.keyboard.press("Control+A")
                    page.keyboard.type(f"{t:g}s")
                    page.keyboard.press("Enter")
                    time.sleep(3.0)
                    page.screenshot(path=str(png))
                    browser.close()
            except PlaywrightError as exc:
                raise ShotError(f"headless Chromium failed: {str(exc).splitlines()[0]}") from None


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("rrd", type=Path)
    p.add_argument("png", type=Path)
    p.add_argument("--time", type=float, default=1.0, help="sim_time of the screenshot, s (default 1)")
    p.add_argument("--viewer", choices=("native", "web"), default="native")
    p.add_argument("--theme", choices=("light", "dark"), default="light", help="web viewer: colour scheme")
    p.add_argument("--chromium", help="web viewer: the Chromium executable (default: chromium on PATH)")
    p.add_argument("--size", default="1600x1000", help="window size WIDTHxHEIGHT (default 1600x1000)")
    p.add_argument("--timeout", type=float, default=120.0, help="give up after this many seconds (default 120)")
    p.add_argument("--settle", type=float, default=NOTICE_S,
                   help=f"native viewer: seconds after its start before the shot, so that its start notice has "
                   f"gone (default {NOTICE_S:g})")
    args = p.parse_args(argv)
    if not re.fullmatch(r"\d+x\d+", args.size):
        p.error(f"--size: expected WIDTHxHEIGHT such as 1600x1000, got {args.size!r}")
    if not args.rrd.is_file():
        print(f"error: {args.rrd}: no such file", file=sys.stderr)
        return 2
    args.png.parent.mkdir(parents=True, exist_ok=True)
    try:
        if args.viewer == "native":
            native_screenshot(args.rrd, args.png, args.time, args.size, args.timeout, args.settle)
        else:
            web_screenshot(args.rrd, args.png, args.time, args.size, args.theme, args.chromium, args.timeout)
    except ShotError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130
    print(args.png)
    return 0


if __name__ == "__main__":
    sys.exit(main())
