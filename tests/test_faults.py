"""Injected faults (reliability issue, item 6): killed runs and drivers, unusable result parts, a
full disk, and the run id of --no-batch. (SIGKILL of a sweep half-way, then a resume equal to an
uninterrupted sweep, is tests/test_sweep_run.py; two sweeps on one folder, test_sweep_results.py.)
"""

from __future__ import annotations

import errno
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from conftest import ROOT

from mjrotor.cli import run as run_cli
from mjrotor.cli import sweep as sweep_cli
from mjrotor.sweep import expand, load_sweep, run_sweep
from mjrotor.sweep.driver import with_engine
from mjrotor.sweep.results import UNREADABLE, ResultStore, comparable
from mjrotor.util.atomic import clean_stale_temporaries

ENV = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}


def python(code: str, *args: str, cwd: Path, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code, *args], cwd=cwd, env=ENV, capture_output=True, text=True,
                          timeout=timeout)


# ---------------------------------------------------------------------------------------------
# a run killed while it writes its recording

KILL_WHILE_WRITING = """
import os, signal, sys, time
import mjrotor.recording.writer as w
real = w.send_plots
def send_then_die(*a, **k):
    real(*a, **k)
    os.kill(os.getpid(), signal.SIGKILL)   # no handler, no finally: the process just ends
    while True:  # never go on writing, whenever the kernel ends the process
        time.sleep(1)
w.send_plots = send_then_die
from mjrotor.run import main
sys.exit(main(sys.argv[1:]))
"""


def test_sigkill_while_writing_leaves_no_rrd_and_the_next_run_cleans_up(tmp_path):
    args = ["x4", "--scenario", "hover", "--duration", "0.2", "--no-crosscheck", "--out", "out"]
    killed = python(KILL_WHILE_WRITING, *args, cwd=tmp_path)
    assert killed.returncode == -signal.SIGKILL
    out = tmp_path / "out"
    assert not list(out.glob("*.rrd"))  # nothing that looks like a finished recording
    (part,) = out.glob(".x4_hover.rrd.*.part")  # the killed writer's temporary file
    assert clean_stale_temporaries(out) == []  # too fresh to tell from a live writer's
    old = time.time() - 60
    os.utime(part, (old, old))
    again = subprocess.run([sys.executable, "-m", "mjrotor.run", *args], cwd=tmp_path, env=ENV, capture_output=True,
                           text=True, timeout=120)
    assert again.returncode == 0, again.stderr
    assert "mjrotor: removed 1 temporary file(s) that killed runs left in out" in again.stderr
    assert sorted(p.name for p in out.iterdir()) == ["x4_hover.rrd"]


def test_a_live_writers_temporary_file_is_not_cleaned(tmp_path):
    from mjrotor.util.atomic import atomic_path

    with atomic_path(tmp_path / "a.rrd") as tmp:
        tmp.write_bytes(b"being written")
        old = time.time() - 60
        os.utime(tmp, (old, old))
        assert clean_stale_temporaries(tmp_path) == []  # locked by this writer
        assert tmp.exists()
    assert (tmp_path / "a.rrd").read_bytes() == b"being written"


# ---------------------------------------------------------------------------------------------
# a full disk (ENOSPC injected where the bytes are written)


def test_full_disk_while_recording_is_one_line_and_leaves_nothing(tmp_path, capsys, monkeypatch):
    import rerun as rr

    import mjrotor.recording.writer as writer

    def flush(self, **kwargs):  # what Rerun's file-writer thread reports when the disk filled
        raise RuntimeError("File-writer thread shut down prematurely")

    class Usage:
        free = 0

    monkeypatch.setattr(rr.RecordingStream, "flush", flush)
    monkeypatch.setattr("mjrotor.cli.job.check_disk", lambda *args: None)  # the disk fills during the flight
    monkeypatch.setattr(writer.shutil, "disk_usage", lambda path: Usage())
    code = run_cli.main(["x4", "--scenario", "hover", "--duration", "0.2", "--no-crosscheck", "--out",
                         str(tmp_path)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1
    assert err[-1] == (f"error: cannot write: {tmp_path}: No space left on device (Rerun: File-writer thread shut "
                       "down prematurely); no recording was kept")
    assert list(tmp_path.iterdir()) == []


STUCK_WRITER = """
import sys, threading
import rerun as rr
import mjrotor.recording.writer as w
w.DISCONNECT_TIMEOUT_S = 0.5
def flush(self, **kwargs):
    raise RuntimeError("Flush timed out - not all log messages were sent")
rr.RecordingStream.flush = flush
rr.RecordingStream.disconnect = lambda self: threading.Event().wait()   # a writer thread that never returns
from mjrotor.run import main
sys.exit(main(sys.argv[1:]))
"""


def test_a_stuck_recording_writer_never_hangs_the_run(tmp_path):
    res = python(STUCK_WRITER, "x4", "--scenario", "hover", "--duration", "0.2", "--no-crosscheck", "--out", "out",
                 cwd=tmp_path, timeout=60)
    assert res.returncode == 1, res.stderr
    assert res.stderr.strip().splitlines()[-1].startswith(
        f"error: cannot write: {tmp_path / 'out'}: Rerun could not write the recording (Flush timed out")
    assert list((tmp_path / "out").iterdir()) == []


SWEEP = """\
name: faults
airframes: [x4]
fields: {mass: [0.5, 0.55, 0.6, 0.65]}
scenarios: [{name: hover, duration: 0.05}]
crosscheck: false
"""


def test_full_disk_during_a_sweep_is_one_line_and_keeps_the_finished_parts(tmp_path, capsys, monkeypatch):
    spec = tmp_path / "s.yaml"
    spec.write_text(SWEEP)
    out = tmp_path / "out"
    real = ResultStore.write_part
    written = []

    def fill_after_two(self, rows, recordings=None):
        if len(written) == 2:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(self.parts / "part-x.parquet"))
        written.append(real(self, rows, recordings))
        return written[-1]

    monkeypatch.setattr(ResultStore, "write_part", fill_after_two)
    monkeypatch.setattr("mjrotor.sweep.plan.MAX_SINGLE_CHUNK", 1)  # one run a part
    code = sweep_cli.main([str(spec), "--out", str(out), "--jobs", "1", "--no-batch", "-q", "--no-plot"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1
    assert err == [f"error: --out {out}: cannot write: {out / 'parts' / 'part-x.parquet'}: No space left on device; "
                   "the runs that finished are kept (the same command resumes)"]
    assert len(written) == 2 and all(pq.read_table(p).num_rows == 1 for p in written)  # intact
    monkeypatch.setattr(ResultStore, "write_part", real)
    again = run_sweep(spec, out, jobs=1, batch=False, progress=False, plot=False)
    assert (again.ran, again.skipped, again.table.num_rows) == (2, 2, 4)


# ---------------------------------------------------------------------------------------------
# result parts that cannot be used


def _row(i: int) -> dict:
    return {"run_id": f"id{i:02d}", "grid": "main", "airframe": "x4", "seed": i, "status": "ok", "metric.a": float(i)}


def test_truncated_corrupted_and_foreign_parts_are_set_aside_once(tmp_path, capsys):
    with ResultStore(tmp_path) as store:
        good = store.write_part([_row(0)])
        truncated = store.write_part([_row(1)])
        corrupted = store.write_part([_row(2)])
    truncated.write_bytes(truncated.read_bytes()[:-40])
    data = bytearray(corrupted.read_bytes())
    data[4:60] = bytes(56)  # the first column chunk's bytes
    corrupted.write_bytes(bytes(data))
    foreign = tmp_path / "parts" / "part-foreign.parquet"
    pq.write_table(pa.table({"x": [1, 2], "other_tool_column": ["a", "b"]}), foreign)
    with ResultStore(tmp_path) as store:
        assert store.done() == {"id00"}  # the unusable parts' runs will be flown again
        table = store.load_rows()
    warnings = capsys.readouterr().err.strip().splitlines()
    assert len(warnings) == 3 and all(w.startswith("warning: result part ") for w in warnings), warnings
    assert f"{foreign} is unusable (not a result part of a sweep (no text column 'run_id'))" in " ".join(warnings)
    aside = tmp_path / "parts" / UNREADABLE
    assert sorted(p.name for p in aside.iterdir()) == sorted(p.name for p in (truncated, corrupted, foreign))
    assert good.exists() and table.column_names == ["run_id", "grid", "airframe", "seed", "status", "metric.a"]
    with ResultStore(tmp_path) as store:  # a later invocation: no warning again
        assert store.done() == {"id00"}
    assert capsys.readouterr().err == ""


def test_a_part_of_another_grid_adds_no_columns(tmp_path):
    spec = tmp_path / "s.yaml"
    spec.write_text(SWEEP)
    points = expand(load_sweep(spec))
    with ResultStore(tmp_path) as store:
        store.write_part([{**_row(9), "metric.from_another_sweep": 1.0}])
        table = store.compact(points)
    assert table.num_rows == 0 and "metric.from_another_sweep" not in table.column_names


def test_a_truncated_part_in_a_sweep_is_flown_again(tmp_path, capsys, monkeypatch):
    spec = tmp_path / "s.yaml"
    spec.write_text(SWEEP)
    out = tmp_path / "out"
    monkeypatch.setattr("mjrotor.sweep.plan.MAX_SINGLE_CHUNK", 1)
    first = run_sweep(spec, out, jobs=1, batch=False, progress=False, plot=False)
    part = sorted((out / "parts").glob("part-*.parquet"))[0]
    part.write_bytes(part.read_bytes()[:100])
    capsys.readouterr()
    again = run_sweep(spec, out, jobs=1, batch=False, progress=False, plot=False)
    assert capsys.readouterr().err.count("warning: result part") == 1
    assert (again.ran, again.skipped) == (1, 3)
    assert comparable(again.table).equals(comparable(first.table))
    third = run_sweep(spec, out, jobs=1, batch=False, progress=False, plot=False)
    assert (third.ran, third.skipped) == (0, 4) and "warning" not in capsys.readouterr().err


# ---------------------------------------------------------------------------------------------
# workers die with their driver

DRIVER = """
import sys
from mjrotor.sweep import run_sweep
run_sweep(sys.argv[1], sys.argv[2], jobs=2, progress=False, plot=False)
"""


def _children(pid: int) -> set[int]:
    kids: set[int] = set()
    for task in Path(f"/proc/{pid}/task").iterdir():
        text = (task / "children").read_text().split()
        kids.update(int(k) for k in text)
    return kids


def _cpu_seconds(pid: int) -> float:
    """User + system CPU time of a process (0 once it is gone)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except FileNotFoundError:
        return 0.0
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except FileNotFoundError:
        return False
    return state != "Z"


@pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="reads the process tree from /proc (Linux)")
def test_workers_die_with_their_driver(tmp_path):
    spec = tmp_path / "s.yaml"
    spec.write_text(SWEEP.replace("duration: 0.05", "duration: 30.0"))  # long enough to be busy when killed
    driver = subprocess.Popen([sys.executable, "-c", DRIVER, str(spec), str(tmp_path / "out")], env=ENV,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline = time.monotonic() + 90
        workers: set[int] = set()
        while len(workers) < 2:  # the pool's two workers (and multiprocessing's resource tracker)
            assert driver.poll() is None and time.monotonic() < deadline, "no workers started"
            workers = {k for k in _children(driver.pid)
                       if "spawn_main" in Path(f"/proc/{k}/cmdline").read_bytes().decode(errors="replace")}
            time.sleep(0.1)
        while min(_cpu_seconds(w) for w in workers) < 1.0:  # an event, not a delay: both are at work
            assert driver.poll() is None and time.monotonic() < deadline, "the workers never got to work"
            time.sleep(0.05)
        driver.kill()
        driver.wait(timeout=10)
        deadline = time.monotonic() + 10
        while any(_alive(w) for w in workers):
            assert time.monotonic() < deadline, f"workers {workers} outlived their driver by 10 s"
            time.sleep(0.1)
    finally:
        try:
            os.killpg(driver.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


# ---------------------------------------------------------------------------------------------
# a run id names everything that changes its numbers


def test_no_batch_gets_its_own_run_ids(tmp_path):
    spec = tmp_path / "c.yaml"
    spec.write_text("airframes: [h6]\nfields: {mass: [0.65, 0.75]}\nscenarios: [{name: step_xyz, duration: 1.0}, "
                    "{name: hover, duration: 0.2}]\n")
    points = expand(load_sweep(spec))
    single = with_engine(points, batch=False)
    assert with_engine(points, batch=True) == points
    for p, s in zip(points, single, strict=True):
        batched = p.backend != "single" and p.batch_key is not None
        assert (s.run_id != p.run_id) == batched
    assert any(p.backend == "batch" for p in points)
    out = tmp_path / "out"
    first = run_sweep(spec, out, jobs=1, progress=False, plot=False)
    other = run_sweep(spec, out, jobs=1, batch=False, progress=False, plot=False)
    n_batched = sum(s.run_id != p.run_id for p, s in zip(points, single, strict=True))
    assert (other.ran, other.skipped) == (n_batched, len(points) - n_batched)  # flown again, not mixed
    assert other.table["run_id"].to_pylist() == [s.run_id for s in single]
    assert first.table["run_id"].to_pylist() == [p.run_id for p in points]


# ---------------------------------------------------------------------------------------------
# a GL back-end without a context is asked once (GLFW aborts the process the second time)

TWO_RENDERERS = """
import mujoco
from mjrotor.sensors.camera import make_renderer
from mjrotor.util.errors import InputError
model = mujoco.MjModel.from_xml_string("<mujoco/>")
for _ in range(3):
    try:
        make_renderer(model, 160, 120, "cam.yaml")
        print("rendered")
    except InputError as exc:
        print(str(exc)[:60])
"""


def test_a_renderer_without_a_display_is_a_message_every_time_never_an_abort(tmp_path):
    env = {k: v for k, v in ENV.items() if k not in ("MUJOCO_GL", "DISPLAY", "WAYLAND_DISPLAY")}
    res = subprocess.run([sys.executable, "-c", TWO_RENDERERS], cwd=tmp_path, env=env, capture_output=True,
                         text=True, timeout=60)
    assert res.returncode == 0, res.stderr[-500:]  # SIGABRT (-6) before: 'recursive initialization'
    lines = res.stdout.strip().splitlines()
    assert lines == ["cam.yaml: camera: the renderer (MUJOCO_GL=glfw (MuJoCo's def"] * 3, lines
