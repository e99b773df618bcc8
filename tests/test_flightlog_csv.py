"""The neutral flight-log CSV: written and read back, its JSON Schema, bad input (one line, exit 2),
a log of 10^7 rows read in bounded memory."""

from __future__ import annotations

import io
import json
import subprocess
import sys
from pathlib import Path

import jsonschema
import numpy as np
import pytest

from mjrotor.cli.main import main as mjrotor_main
from mjrotor.logs import read_log
from mjrotor.logs.csvread import read_csv_log
from mjrotor.logs.csvwrite import write_csv_log
from mjrotor.types.telemetry import FlightLog
from mjrotor.util.errors import InputError

ROOT = Path(__file__).resolve().parents[1]
HEADER = "t,x,y,z,qw,qx,qy,qz,vx,vy,vz,wx,wy,wz,ax,ay,az,thrust"


def hover_rows(n: int = 50, *, az: float = 9.81, q=(1.0, 0.0, 0.0, 0.0), dt: float = 0.01) -> list[str]:
    """Rows of a vehicle hovering at 1 m (the IMU reading az)."""
    qw, qx, qy, qz = q
    return [f"{k * dt:.4f},0,0,1,{qw},{qx},{qy},{qz},0,0,0,0,0,0,0,0,{az},4.9" for k in range(n)]


def write(tmp_path: Path, lines: list[str], name: str = "log.csv") -> Path:
    path = tmp_path / name
    path.write_text("\n".join(lines) + "\n")
    return path


def synthetic_log(n: int = 300, n_rotors: int = 4, seed: int = 0) -> FlightLog:
    rng = np.random.default_rng(seed)
    t = np.cumsum(rng.uniform(0.004, 0.006, n))
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return FlightLog(time=t, position=rng.normal(size=(n, 3)), quaternion=q, velocity=rng.normal(size=(n, 3)),
                     omega_body=rng.normal(size=(n, 3)), accel=rng.normal(size=(n, 3)),
                     thrust=rng.uniform(1, 10, n), rotor_speed=rng.uniform(0, 2000, (n, n_rotors)),
                     rotor_command=rng.uniform(0, 1, (n, n_rotors)), voltage=rng.uniform(10, 12, n))


def test_a_written_log_reads_back_to_12_digits(tmp_path):
    log = synthetic_log()
    path = tmp_path / "out.csv"
    write_csv_log(path, log, ["made by a test"])
    back = read_csv_log(path)
    assert back.present() == log.present() and back.n_rotors == 4
    for name in ["time", *log.present()]:
        np.testing.assert_allclose(getattr(back, name), getattr(log, name), rtol=1e-11, atol=1e-12, err_msg=name)
    text = path.read_text()
    assert text.startswith("# frames: world z up; body FLU") and "# made by a test" in text
    assert not list(tmp_path.glob(".*.part"))  # written atomically: no temporary left


def test_rows_validate_against_the_committed_json_schema(tmp_path):
    schema = json.loads((ROOT / "schemas" / "flightlog.schema.json").read_text())
    jsonschema.Draft202012Validator.check_schema(schema)
    check = jsonschema.Draft202012Validator(schema)
    path = tmp_path / "out.csv"
    write_csv_log(path, synthetic_log(20), [])
    lines = [ln for ln in path.read_text().splitlines() if not ln.startswith("#")]
    names = lines[0].split(",")
    for line in lines[1:]:
        row = dict(zip(names, map(float, line.split(",")), strict=True))
        assert not list(check.iter_errors(row))
    bad = dict(row)
    bad["vz2"] = 1.0  # an unknown column
    assert list(check.iter_errors(bad))
    partial = {k: v for k, v in row.items() if k != "qz"}  # a group not complete
    assert list(check.iter_errors(partial))
    high = dict(row, u_0=1.5)  # a command beyond 0..1
    assert list(check.iter_errors(high))


def test_every_start_and_end_keep_a_part(tmp_path):
    path = write(tmp_path, [HEADER, *hover_rows(100)])
    assert read_log(path).n_samples == 100
    assert read_log(path, every=10).n_samples == 10
    part = read_log(path, start=0.2, end=0.5)
    assert part.time[0] == pytest.approx(0.2) and part.time[-1] == pytest.approx(0.5)


def _no_actuation(tmp_path):
    rows = [r.rsplit(",", 1)[0] for r in hover_rows()]
    return write(tmp_path, [HEADER.rsplit(",", 1)[0], *rows])


def _ned(tmp_path):  # an FRD log given as z-up: the IMU reads -g at rest
    return write(tmp_path, [HEADER, *hover_rows(az=-9.81)])


def _ned_attitude(tmp_path):  # body FLU but the attitude turned by pi about x (NED): world z reads -g
    return write(tmp_path, [HEADER, *hover_rows(q=(0.0, 1.0, 0.0, 0.0))])


def _scaled_quaternion(tmp_path):
    rows = hover_rows()
    rows[7] = rows[7].replace(",1,1.0,0.0,0.0,0.0,", ",1,0.5,0.0,0.0,0.0,", 1)
    return write(tmp_path, [HEADER, *rows])


def _time_back(tmp_path):
    rows = hover_rows()
    rows[10] = "0.0500" + rows[10][6:]
    return write(tmp_path, [HEADER, *rows])


def _nan_row(tmp_path):
    rows = hover_rows()
    rows[5] = "0.0500,0,0,1,1,0,0,0,0,0,0,0,0,0,nan,0,9.81,4.9"
    return write(tmp_path, [HEADER, *rows])


def _velocity_sign(tmp_path):  # vz of the opposite sign to the climb
    rows = [f"{k * 0.01:.4f},0,0,{1 + 0.5 * k * 0.01},1,0,0,0,0,0,-0.5,0,0,0,0,0,9.81,4.9" for k in range(50)]
    return write(tmp_path, [HEADER, *rows])


@pytest.mark.parametrize(
    "make, expected",
    [
        (_no_actuation, "replay needs the actuation: columns thrust (N), or omega_0 .. omega_{N-1} (rad/s), or "
                        "u_0 .. u_{N-1} (0..1); the log has x, y, z, qw, qx, qy, qz, vx, vy, vz, wx, wy, wz, "
                        "ax, ay, az"),
        (_ned, "columns ax, ay, az: at rest or hovering (50 rows) the IMU reads az = -9.81 m/s^2; expected about +9.81 "
               "in body FLU (z up): this looks like an FRD (z down) log"),
        (_ned_attitude, "columns qw, qx, qy, qz: at rest or hovering the quaternion turns the IMU's specific force to "
                        "world z = -9.81 m/s^2; expected about +9.81 in a z-up world: this looks like an NED"),
        (_scaled_quaternion, ":9: the quaternion (qw, qx, qy, qz) has norm 0.5; expected a unit quaternion"),
        (_time_back, ":12: t = 0.05 s does not come after the row before's 0.09 s; expected strictly increasing time"),
        (_nan_row, ":7: column 'ax' is nan; expected a finite number"),
        (_velocity_sign, "column vz: the velocity has the opposite sign of the change of z"),
    ],
)
def test_bad_logs_are_one_line_exit_2(tmp_path, capsys, make, expected):
    path = make(tmp_path)
    assert mjrotor_main(["replay", str(path), "--airframe", "x4", "--no-record"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0, err
    assert err.startswith(f"error: {path}") and expected in err, err


@pytest.mark.parametrize(
    "text, expected",
    [
        ("", "no header line"),
        (HEADER + "\n", "no rows"),
        ("t,x,y\n0,1,2\n", "column(s) z missing; position needs all of x, y, z"),
        ("t,x,y,z,vz2\n0,0,0,0,0\n", "unknown column 'vz2'"),
        ("t,t\n0,0\n", "column 't' appears twice"),
        ("x,y,z\n0,0,0\n", "no column 't'"),
        ("t,omega_0,omega_2\n0,1,1\n", "column omega_1 missing"),
        ("t,omega_0,u_0,u_1\n0,1,0.5,0.5\n", "2 u_i columns but 1 omega_i columns"),
        ("t,x,y,z\n0,0,0,abc\n", ":2: column 'z': expected a number, got 'abc'"),
        ("t,x,y,z\n0,0,0\n", ":2: 3 fields; the header has 4 columns"),
        ("t,u_0\n0,1.5\n0.1,0.5\n", ":2: column 'u_0' is 1.5; expected 0 to 1"),
        ("t,thrust\n0,-1\n0.1,1\n", ":2: column 'thrust' is -1; expected >= 0"),
        ("t,thrust\n0,1\n", "one row; expected at least two rows"),
        ("t,x\0,y\n", "holds NUL bytes"),
    ],
)
def test_bad_csv_text_is_one_line(tmp_path, text, expected):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(InputError) as err:
        read_log(path)
    message = str(err.value)
    assert "\n" not in message and message.startswith(str(path)) and expected in message, message


def test_paths_that_are_no_log_are_refused(tmp_path):
    for path, expected in ((tmp_path, "a directory"), (tmp_path / "none.csv", "cannot read: No such file"),
                           (Path("/dev/zero"), "not a regular file")):
        with pytest.raises(InputError, match=expected):
            read_log(path)
    fake = tmp_path / "fake.ulg"
    fake.write_bytes(b"not a ulog at all")
    with pytest.raises(InputError, match="not a ULog file"):
        read_log(fake)


class Rows(io.RawIOBase):
    """A CSV of ``n`` rows ``t,thrust`` made as it is read (140 MB for 10^7 rows, never in memory):
    t an 8-digit count, so the rows are made with numpy's byte arithmetic."""

    def __init__(self, n: int, block: int = 100_000) -> None:
        self.n, self.block, self.done = n, block, 0
        self.pending = memoryview(b"t,thrust\n")

    def readable(self) -> bool:
        return True

    def _more(self) -> bytes:
        k = np.arange(self.done, min(self.done + self.block, self.n))
        self.done = int(k[-1]) + 1
        rows = np.empty((len(k), 14), dtype=np.uint8)
        for j in range(8):
            rows[:, 7 - j] = ord("0") + (k // 10**j) % 10
        rows[:, 8:] = np.frombuffer(b",4.90\n", dtype=np.uint8)
        return rows.tobytes()

    def readinto(self, buffer) -> int:
        if not len(self.pending) and self.done < self.n:
            self.pending = memoryview(self._more())
        size = min(len(buffer), len(self.pending))
        buffer[:size] = self.pending[:size]
        self.pending = self.pending[size:]
        return size


BIG = """
import io, resource, sys
sys.path.insert(0, {tests!r})
from test_flightlog_csv import Rows
from mjrotor.logs.csvread import read_csv_log
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
log = read_csv_log(io.BufferedReader(Rows({n}), buffer_size=1 << 20), every=1000, source="big.csv")
after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(log.n_samples, float(log.time[-1]), float(log.thrust.min()), float(log.thrust.max()), (after - before) * 1024)
"""


def _read_big(n: int) -> tuple[int, float, float, float, float]:
    code = BIG.format(tests=str(Path(__file__).parent), n=n)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, check=True,
                         cwd=ROOT).stdout.split()
    return int(out[0]), float(out[1]), float(out[2]), float(out[3]), float(out[4])


def test_ten_million_rows_are_read_in_bounded_memory():
    """10^7 rows (140 MB of text, made as they are read) through the reader keeping every 1000th:
    the process's peak memory grows by what 10^6 rows make it grow (a few blocks of 4 MiB), not
    with the length of the file, and by less than 96 MiB."""
    n, last, lo, hi, grown = _read_big(10_000_000)
    assert n == 10_000 and last == 9_999_000 and lo == hi == 4.9
    small = _read_big(1_000_000)[4]
    assert grown < small + 16 * 1024**2 and grown < 96 * 1024**2, (grown / 1024**2, small / 1024**2)


def test_too_many_rows_are_refused_before_they_fill_memory(tmp_path, monkeypatch):
    monkeypatch.setenv("MJROTOR_MAX_LOG_ROWS", "1000")
    path = write(tmp_path, ["t,thrust", *(f"{k},4.9" for k in range(100_000))])
    with pytest.raises(InputError, match=r"about 100,\d{3} rows to keep, more than the 1,000 a log may hold in memory "
                                         r"\(MJROTOR_MAX_LOG_ROWS\); read a part \(--start/--end\) or every k-th row"):
        read_log(path)
    assert read_log(path, every=200).n_samples == 500
    with pytest.raises(InputError, match="stream.csv: more rows to keep than the 1,000 a log may hold in memory"):
        read_csv_log(io.BytesIO(path.read_bytes()), source="stream.csv")
