"""The hostile inputs of the security review, each run as a command: exit status, wall time, peak memory.

    python scripts/reproducers.py            # a table: case, exit, seconds, MB, the first line of stderr
    python scripts/reproducers.py --keep DIR # keep the hostile files

Each case builds its file in a temporary folder and runs ``python -m mjrotor ...`` in a fresh
process under ``/usr/bin/time`` (peak resident memory), with a 60 s limit. What every case must show:
exit 2 and one line on stderr (or the documented success, exit 0), no traceback, within 5 s and
under 500 MB. The load of the machine is printed beside the table.
"""

from __future__ import annotations

import argparse
import base64
import json
import os
import pickle
import struct
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
POLICY = ROOT / "docs" / "policies" / "hover_h6_ctbr.json"
SAMPLE_ULOG = ROOT / "tests" / "data" / "px4" / "sample_px4_events_params.ulg"


class _Payload:
    def __init__(self, marker: str) -> None:
        self.marker = marker

    def __reduce__(self):
        return (exec, (f"open({self.marker!r}, 'w').write('ran')",))


def hostile_zip(d: Path) -> Path:
    blob = base64.b64encode(pickle.dumps(_Payload(str(d / "PAYLOAD_RAN")))).decode()
    z = d / "hover_h6_ctbr.zip"
    with zipfile.ZipFile(z, "w") as f:
        f.writestr("data", json.dumps({"policy_class": {":serialized:": blob}}))
    return z


def policy_variant(d: Path, name: str, change) -> Path:
    data = json.loads(POLICY.read_text())
    change(data)
    (d / f"{name}.safetensors").write_bytes(POLICY.with_suffix(".safetensors").read_bytes())
    data["weights"] = f"{name}.safetensors"
    p = d / f"{name}.json"
    p.write_text(json.dumps(data))
    return p


def nested_ulog(d: Path) -> Path:
    """A small ULog whose formats nest arrays of arrays: 255**3 fields when subscribed."""
    def msg(kind: bytes, body: bytes) -> bytes:
        return struct.pack("<HB", len(body), kind[0]) + body
    out = b"ULog\x01\x12\x35\x01" + struct.pack("<Q", 0)
    out += msg(b"B", bytes(40))
    out += msg(b"F", b"t0:uint64_t timestamp;uint8_t[255] a")
    out += msg(b"F", b"t1:uint64_t timestamp;t0[255] b")
    out += msg(b"F", b"t2:uint64_t timestamp;t1[255] c")
    out += msg(b"A", b"\x00\x01\x00t2")
    p = d / "nested.ulg"
    p.write_bytes(out)
    return p


def cases(d: Path) -> list[tuple[str, list[str], dict[str, str]]]:
    w = d.joinpath
    w("fifo").exists() or os.mkfifo(w("fifo"))
    w("nuser.xml").write_text('<mujoco><size nuserdata="2000000000"/></mujoco>')
    w("hfield.xml").write_text('<mujoco><asset><hfield name="h" nrow="20000" ncol="20000" size="1 1 1 0.1"/>'
                               "</asset></mujoco>")
    w("texture.xml").write_text('<mujoco><asset><texture name="t" type="2d" builtin="checker" width="40000" '
                                'height="40000"/></asset></mujoco>')
    w("replicate.xml").write_text('<mujoco><worldbody><replicate count="1000" offset="1 0 0"><replicate count="1000" '
                                  'offset="0 1 0"><replicate count="1000" offset="0 0 1"><body><geom size="0.1"/>'
                                  "</body></replicate></replicate></replicate></worldbody></mujoco>")
    w("memory.xml").write_text('<mujoco><size memory="3G"/></mujoco>')
    with open(w("huge.xml"), "wb") as fh:
        fh.truncate(3 * 1024**3)
    w("bodies.xml").write_text("<mujoco><worldbody>" + "".join(
        f'<body pos="{i % 100 * 0.05} {i // 100 * 0.05} 0.1"><geom size="0.02"/></body>' for i in range(20000))
        + "</worldbody></mujoco>")
    w("include_fifo.xml").write_text('<mujoco><include file="fifo"/></mujoco>')
    w("nan.xml").write_text('<mujoco><worldbody><site name="s" pos="nan 0 1"/></worldbody></mujoco>')
    raw = SAMPLE_ULOG.read_bytes()
    w("short.ulg").write_bytes(raw[:37])
    w("cut.ulg").write_bytes(raw[: len(raw) // 2])
    with open(w("zeros.ulg"), "wb") as fh:
        fh.write(raw[:16])
        fh.truncate(20 * 1024**2)
    nested_ulog(d)
    w("grids.yaml").write_text("airframes: [x4]\nscenarios: [hover]\ngrids:\n" + "".join(
        f"  - {{name: g{i}, airframes: [x4, h6], scenarios: [hover]}}\n" for i in range(60000)))
    z = hostile_zip(d)
    unknown = policy_variant(d, "unknown_key", lambda p: p["env"].update(foo=1))
    env_list = policy_variant(d, "env_list", lambda p: p.update(env=[1, 2]))
    long_ep = policy_variant(d, "long_episode", lambda p: p["env"].update(episode_s=1e7))
    fast = policy_variant(d, "fast_physics", lambda p: p["env"].update(physics_hz=1e9))
    run = ["run", "x4", "--no-record", "--duration", "0.1", "--no-crosscheck"]
    env: dict[str, str] = {}
    return [
        ("baseline: a 1 ms hover (success: the start-up)", ["run", "x4", "--scenario", "hover", "--duration", "0.001",
                                                          "--no-crosscheck", "--no-record"], env),
        ("policy: hostile stable-baselines3 zip", ["run", "h6", "--policy", str(z), "--out", str(d / "out")], env),
        ("policy: --name ../../x", ["run", "h6", "--policy", str(POLICY), "--name", "../../x"], env),
        ("policy: --name /abs/x", ["run", "h6", "--policy", str(POLICY), "--name", "/abs/x"], env),
        ("policy: --name of 300 bytes", ["run", "h6", "--policy", str(POLICY), "--name", "a" * 300], env),
        ("policy: unknown env key", ["run", "h6", "--policy", str(unknown), "--no-record"], env),
        ("policy: env [1, 2]", ["run", "h6", "--policy", str(env_list), "--no-record"], env),
        ("policy: episode_s 1e7", ["run", "h6", "--policy", str(long_ep), "--no-record"], env),
        ("policy: physics_hz 1e9", ["run", "h6", "--policy", str(fast), "--no-record"], env),
        ("policy: the shipped one (success)", ["run", "h6", "--policy", str(POLICY), "--seed", "7", "--no-record"],
         env),
        ("scene: nuserdata 2e9", [*run, "--scene", str(w("nuser.xml"))], env),
        ("scene: hfield 20000 x 20000", [*run, "--scene", str(w("hfield.xml"))], env),
        ("scene: texture 40000 x 40000", [*run, "--scene", str(w("texture.xml"))], env),
        ("scene: replicate 1000^3", [*run, "--scene", str(w("replicate.xml"))], env),
        ("scene: memory 3G", [*run, "--scene", str(w("memory.xml"))], env),
        ("scene: a 3 GiB file", [*run, "--scene", str(w("huge.xml"))], env),
        ("scene: 20,000 bodies", [*run, "--scene", str(w("bodies.xml"))], env),
        ("scene: include of a FIFO", [*run, "--scene", str(w("include_fifo.xml"))], env),
        ("scene: the scene a FIFO", [*run, "--scene", str(w("fifo"))], env),
        ("scene: /etc/passwd", [*run, "--scene", "/etc/passwd"], env),
        ("scene: NaN spawn site", [*run, "--scene", str(w("nan.xml")), "--spawn", "s"], env),
        ("ulog: 37 bytes", ["import", "px4", str(w("short.ulg")), "-o", str(d / "a.yaml")], env),
        ("ulog: 20 MiB of zeros", ["import", "px4", str(w("zeros.ulg")), "-o", str(d / "a.yaml")], env),
        ("ulog: nested formats", ["import", "px4", str(w("nested.ulg")), "-o", str(d / "a.yaml")], env),
        ("ulog: a FIFO", ["import", "px4", str(w("fifo")), "-o", str(d / "a.yaml")], env),
        ("ulog: cut in half (success, YAML on stdout)", ["import", "px4", str(w("cut.ulg")), "--omega-max", "1000",
                                                         "--mass", "1", "--inertia", "0.01", "0.01", "0.02"], env),
        ("props fit a FIFO", ["props", "fit", str(w("fifo"))], env),
        ("--vehicles 100000", [*run, "--vehicles", "100000"], env),
        ("sweep: 60,000 sub-grids", ["sweep", str(w("grids.yaml")), "--out", str(d / "sweep")], env),
        ("MJROTOR_MAX_RUN_MEMORY=inf", run, {"MJROTOR_MAX_RUN_MEMORY": "inf"}),
        ("MJROTOR_MAX_RUN_MEMORY=1e400", run, {"MJROTOR_MAX_RUN_MEMORY": "1e400"}),
        ("MJROTOR_MAX_RUN_MEMORY=-1", run, {"MJROTOR_MAX_RUN_MEMORY": "-1"}),
    ]


def run_case(args: list[str], extra: dict[str, str], cwd: Path) -> tuple[int, float, float, str, str]:
    env = {**os.environ, **extra, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    stats = cwd / "time.txt"
    cmd = ["/usr/bin/time", "-f", "%e %M", "-o", str(stats), sys.executable, "-m", "mjrotor", *args]
    t0 = time.perf_counter()
    try:
        res = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=60)
    except subprocess.TimeoutExpired:
        return -1, time.perf_counter() - t0, float("nan"), "TIMEOUT (60 s)", ""
    wall, kb = stats.read_text().split()[-2:]
    return res.returncode, float(wall), float(kb) / 1024, res.stderr, res.stdout


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--keep", type=Path, help="build the files here and keep them")
    p.add_argument("-k", default="", help="only the cases whose name contains this")
    args = p.parse_args()
    d = args.keep or Path(tempfile.mkdtemp(prefix="mjrotor-reproducers-"))
    d.mkdir(parents=True, exist_ok=True)
    print(f"load average {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} (before)")
    bad = 0
    for name, argv, extra in cases(d):
        if args.k not in name:
            continue
        code, wall, mb, err, out = run_case(argv, extra, d)
        lines = [line for line in err.strip().splitlines() if line.strip()]
        success = "success" in name
        ok = ("Traceback" not in err and (wall < 5.0 or success) and mb < 500
              and (code == 0 if success else (code == 2 and len(lines) == 1 and lines[0].startswith("error: "))))
        if "YAML on stdout" in name:
            import yaml

            try:
                yaml.safe_load(out)
            except yaml.YAMLError:
                ok = False
        bad += not ok
        first = lines[-1] if lines else ""
        print(f"{'ok ' if ok else 'BAD'} {name:<44} exit {code:>3}  {wall:5.2f} s  {mb:6.0f} MB  {first[:150]}")
    if (d / "PAYLOAD_RAN").exists():
        print("BAD the hostile zip's payload ran")
        bad += 1
    print(f"load average {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} (after); {bad} case(s) not met")
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
