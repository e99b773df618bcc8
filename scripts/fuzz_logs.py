"""The flight-log readers' families of the fuzz campaign (``python scripts/fuzz.py --families log_csv_valid,...``;
registered in scripts/fuzz_families.py as ``log_*``).

Every example is one flight-log file of one of five families, through read -> replay (a short
horizon) -> identify where the log holds enough:

* ``csv_valid``: a neutral CSV that should read: a hover or a climb with random numbers within
  their ranges, random groups of columns, random rates, jittered stamps and gaps;
* ``csv_mutation``: a valid CSV with one to four cells, rows or header names replaced (NaN,
  infinities, huge or odd numbers, words, empty fields, a column dropped or repeated, time going
  back, a quaternion scaled, CRLF line ends, a byte-order mark, comments and blank lines);
* ``csv_raw``: text that is not a log: random bytes, a valid file cut short or with bytes flipped,
  a header alone, a line of a megabyte, NULs;
* ``ulog``: PX4's sample ULog (tests/data/px4) cut short, with bytes flipped, its header alone,
  its magic bytes before random bytes;
* ``special``: a folder, a FIFO, /dev/zero, /dev/null, a link loop, a missing or empty file.

The outcomes are those of scripts/fuzz.py: ``accepted`` (read, replayed, every figure finite),
``refused`` (a one-line MjrotorError naming the file), ``diverged`` (a rollout left its bounds:
a SimulationError in one line), or a defect: ``crash``, ``nan``, ``hang``, ``bad_message``.
"""

from __future__ import annotations

import math
import random
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from fuzzguard import guarded, special_path  # noqa: E402  (scripts/fuzzguard.py)

ROOT = Path(__file__).resolve().parents[1]
ULOG = ROOT / "tests" / "data" / "px4" / "sample_px4_events.ulg"
FAMILIES = ("csv_valid", "csv_mutation", "csv_raw", "ulog", "special")
GROUPS = {"position": "x,y,z", "quaternion": "qw,qx,qy,qz", "velocity": "vx,vy,vz", "omega_body": "wx,wy,wz",
          "accel": "ax,ay,az", "thrust": "thrust", "voltage": "voltage"}  # fmt: skip
ODD = ["nan", "NaN", "inf", "-inf", "1e308", "-1e308", "1e-320", "", " ", "abc", "0x1F", "1,2", "--1", "1e",
       "9" * 400, "\u00e9", "True", "None", "[1]"]  # fmt: skip


def _rows(rnd: random.Random) -> tuple[list[str], list[list[float]]]:
    n = rnd.choice([2, 3, 10, 50, 200, 800])
    dt = rnd.choice([0.001, 0.002, 0.01, 0.02])
    groups = [g for g in GROUPS if rnd.random() < 0.95]
    n_rotors = rnd.choice([0, 0, 4, 6]) if rnd.random() < 0.6 else 0
    cols = ["t"]
    for g in groups:
        cols += GROUPS[g].split(",")
    cols += [f"omega_{i}" for i in range(n_rotors)] + [f"u_{i}" for i in range(n_rotors if rnd.random() < 0.7 else 0)]
    t = np.cumsum(np.full(n, dt) * np.array([rnd.uniform(0.6, 1.4) for _ in range(n)]))
    if n > 20 and rnd.random() < 0.3:
        t[n // 2 :] += rnd.uniform(0.1, 2.0)  # a gap
    climb = rnd.uniform(-1, 1)
    yaw = rnd.uniform(-math.pi, math.pi)
    rows = []
    for k in range(n):
        row = {"t": t[k], "x": rnd.uniform(-1e-3, 1e-3), "y": 0.0, "z": 1.0 + climb * t[k], "qw": math.cos(yaw / 2),
               "qx": 0.0, "qy": 0.0, "qz": math.sin(yaw / 2), "vx": 0.0, "vy": 0.0, "vz": climb,
               "wx": rnd.gauss(0, 0.01), "wy": rnd.gauss(0, 0.01), "wz": rnd.gauss(0, 0.01),
               "ax": rnd.gauss(0, 0.1), "ay": rnd.gauss(0, 0.1), "az": 9.81 + rnd.gauss(0, 0.2),
               "thrust": rnd.uniform(3, 8), "voltage": rnd.uniform(10, 12.6)}
        for i in range(n_rotors):
            row[f"omega_{i}"] = rnd.uniform(900, 1300)
            row[f"u_{i}"] = rnd.uniform(0.3, 0.7)
        rows.append([row[c] for c in cols])
    return cols, rows


def _text(cols: list[str], rows: list[list]) -> str:
    return ",".join(cols) + "\n" + "".join(",".join(str(v) for v in r) + "\n" for r in rows)


def csv_valid(rnd: random.Random) -> bytes:
    cols, rows = _rows(rnd)
    return _text(cols, rows).encode()


def csv_mutation(rnd: random.Random) -> bytes:
    cols, rows = _rows(rnd)
    table: list[list] = [list(r) for r in rows]
    for _ in range(rnd.randint(1, 4)):
        choice = rnd.randrange(9)
        r, c = rnd.randrange(len(table)), rnd.randrange(len(cols))
        if c >= len(table[r]):  # an empty row inserted before, or a column dropped
            continue
        if choice <= 2:
            table[r][c] = rnd.choice(ODD)
        elif choice == 3:
            del cols[c]
            for row in table:
                if c < len(row):
                    del row[c]
            if not cols:
                cols = ["t"]
                table = [[0.0] for _ in table]
        elif choice == 4:
            cols.append(rnd.choice(cols))
            for row in table:
                row.append(row[-1] if row else 0.0)
        elif choice == 5:
            table[r][0] = -abs(float(table[r][0]) if isinstance(table[r][0], float) else 1.0)
        elif choice == 6 and "qw" in cols:
            i = cols.index("qw")
            table[r][i] = rnd.choice([0.0, 0.5, 2.0, -1.0])
        elif choice == 7:
            cols[c] = rnd.choice(["vz2", "T", "omega_99", "u_-1", "", " t", "t\t"])
        else:
            table.insert(r, [])
    text = _text(cols, table)
    if rnd.random() < 0.2:
        text = text.replace("\n", "\r\n")
    if rnd.random() < 0.1:
        text = "\ufeff" + text
    if rnd.random() < 0.2:
        lines = text.splitlines(keepends=True)
        lines.insert(rnd.randrange(len(lines) + 1), rnd.choice(["# a comment\n", "\n", "   \n", "#\n"]))
        text = "".join(lines)
    return text.encode("utf-8", "surrogatepass")


def csv_raw(rnd: random.Random) -> bytes:
    good = csv_valid(rnd)
    choice = rnd.randrange(7)
    if choice == 0:
        return bytes(rnd.randrange(256) for _ in range(rnd.randint(0, 500)))
    if choice == 1:
        return good[: rnd.randrange(len(good) + 1)]
    if choice == 2:
        data = bytearray(good)
        for _ in range(rnd.randint(1, 10)):
            data[rnd.randrange(len(data))] = rnd.randrange(256)
        return bytes(data)
    if choice == 3:
        return good.split(b"\n", 1)[0] + b"\n"
    if choice == 4:
        return b"t,thrust\n" + b"1" * rnd.choice([1000, 100_000, 1_000_000]) + b",1\n"
    if choice == 5:
        return good.replace(b",", b"\0", 3)
    return b"t,thrust\n" + b"".join(f"{k},{rnd.uniform(0, 9)}\n".encode() for k in range(rnd.randint(0, 5)))


def ulog(rnd: random.Random) -> bytes:
    data = ULOG.read_bytes()
    choice = rnd.randrange(5)
    if choice == 0:
        return data[: rnd.randrange(16, len(data))]
    if choice == 1:
        out = bytearray(data)
        for _ in range(rnd.randint(1, 30)):
            out[rnd.randrange(16, len(out))] = rnd.randrange(256)
        return bytes(out)
    if choice == 2:
        return data[:16]
    if choice == 3:
        return data[:16] + bytes(rnd.randrange(256) for _ in range(rnd.randint(0, 5000)))
    start = rnd.randrange(16, len(data) - 1000)  # a stretch of messages removed
    return data[:start] + data[start + rnd.randrange(1, 1000):]


_SPECIAL = ("dir", "fifo", "dev_zero", "dev_null", "loop", "empty", "missing")


def special_file(rnd: random.Random, tmp: Path) -> Path:
    choice = rnd.randrange(len(_SPECIAL))
    return special_path(_SPECIAL[choice], tmp / f"special{rnd.randrange(10**9)}.csv", tmp)


def make_example(family: str, rnd: random.Random, tmp: Path, index: int) -> Path:
    if family == "special":
        return special_file(rnd, tmp)
    suffix = ".ulg" if family == "ulog" else ".csv"
    p = tmp / f"log{index}{suffix}"
    p.write_bytes({"csv_valid": csv_valid, "csv_mutation": csv_mutation, "csv_raw": csv_raw, "ulog": ulog}[family](rnd))
    return p


def check_log_file(path: Path, *, timeout: float = 20.0) -> tuple[str, str]:
    """(outcome, detail) of one log file: read, replay over 0.1 s horizons, identify when it can."""

    def run() -> tuple[str, str]:
        from mjrotor.logs import read_log
        from mjrotor.logs.identify import identify
        from mjrotor.logs.reading import airframe_for_log
        from mjrotor.logs.replay import ReplayOptions, replay
        from mjrotor.model.airframe import load_airframe
        from mjrotor.util.jsonable import nonfinite

        log = read_log(path)
        arrays = {name: getattr(log, name) for name in ["time", *log.present()]}
        if any(not np.isfinite(a).all() for a in arrays.values()):
            return "nan", "non-finite values in the log read"
        n = log.n_rotors or 4
        airframe, _ = airframe_for_log(log, load_airframe({4: "x4", 6: "h6"}.get(n, "x4")))
        if log.n_rotors not in (None, airframe.n_rotors):
            return "accepted", "read (no airframe of its rotor count to replay it with)"
        result = replay(log, airframe, ReplayOptions(horizons=(0.1,), restart_every=0.5)).as_dict()
        bad = [p for p, _ in nonfinite({k: v for k, v in result.items() if k != "nominal"})
               if not p.startswith("rollout")]  # a rollout figure of no valid restart is nan by design
        if bad:
            return "nan", f"non-finite {bad[:5]}"
        if log.accel is not None and log.duration > 4.0:
            ident = identify(log, airframe).as_dict()
            bad = [p for p, _ in nonfinite(ident["values"]) if not p.endswith("standard_error")]
            if bad:
                return "nan", f"identify: non-finite {bad[:5]}"
        return "accepted", ""

    return guarded(run, timeout, lambda msg: msg.startswith(str(path)), diverges=True)


def warm_up() -> None:
    """Compile what is compiled once (numba, MuJoCo) before the clock runs."""
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "warm.csv"
        p.write_bytes(csv_valid(random.Random(3)))
        check_log_file(p, timeout=600.0)
