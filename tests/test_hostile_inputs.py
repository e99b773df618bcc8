"""The hostile inputs of the security review, one regression test each (time bounds in CPU time,
which the machine's load does not move): a one-line error naming the
file and the field (exit 2 on the command line, InputError through the API), or the documented
success; never a traceback, a hang, an unbounded allocation or library noise before the error.
(``scripts/reproducers.py`` runs the same inputs as commands, with their time and memory.)"""

from __future__ import annotations

import math
import os
import struct
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from mjrotor.cli.main import main as mjrotor
from mjrotor.util.errors import InputError

ROOT = Path(__file__).resolve().parents[1]
SAMPLE_ULOG = ROOT / "tests" / "data" / "px4" / "sample_px4_events_params.ulg"
BODY_ARGS = ["--omega-max", "1000", "--mass", "1", "--inertia", "0.01", "0.01", "0.02"]
RUN = ["run", "x4", "--no-record", "--duration", "0.05", "--no-crosscheck"]


def one_line(capsys, code: int, expected: int = 2) -> str:
    out = capsys.readouterr()
    lines = [line for line in out.err.strip().splitlines() if line.strip()]
    assert code == expected, out.err
    assert len(lines) == 1 and lines[0].startswith("error: ") and "Traceback" not in out.err, out.err
    return lines[0]


# ---------------------------------------------------------------------------------------------
# scenes


SCENES = {
    "nuser": ('<mujoco><size nuserdata="2000000000"/></mujoco>', "<size nuserdata='2000000000'>: at most 1,000,000"),
    "hfield": ('<mujoco><asset><hfield name="h" nrow="20000" ncol="20000" size="1 1 1 0.1"/></asset></mujoco>',
               "20,000 x 20,000 samples, more than the 4,000,000"),
    "texture": ('<mujoco><asset><texture name="t" type="2d" builtin="checker" width="40000" height="40000"/></asset>'
                "</mujoco>", "1,600,000,000 pixels, more than the 16,777,216"),
    "replicate": ('<mujoco><worldbody><replicate count="1000" offset="1 0 0"><replicate count="1000" offset="0 1 0">'
                  '<replicate count="1000" offset="0 0 1"><body><geom size="0.1"/></body></replicate></replicate>'
                  "</replicate></worldbody></mujoco>", "at least 1,000,000,000 bodies (replicas counted)"),
    "memory": ('<mujoco><size memory="3G"/></mujoco>', "<size memory='3G'>: more than the 256 MiB"),
    "dtd": ('<?xml version="1.0"?><!DOCTYPE l [<!ENTITY a "b">]><mujoco/>', "a DTD (<!DOCTYPE or <!ENTITY)"),
    "loop": ('<mujoco><include file="loop.xml"/></mujoco>', "includes nested deeper than 16 levels"),
    "passwd": ('<mujoco><include file="/etc/passwd"/></mujoco>', "included file /etc/passwd: MuJoCo cannot load it"),
    "model": ('<mujoco><asset><model name="m" file="other.xml"/></asset></mujoco>', "<model file=...>"),
    "mesh": ('<mujoco><asset><mesh name="s" builtin="sphere" params="1000"/></asset></mujoco>',
             "resolutions up to 64"),
}


@pytest.mark.parametrize("name", list(SCENES))
def test_a_scene_asking_too_much_is_one_line(tmp_path, capsys, name):
    text, needle = SCENES[name]
    p = tmp_path / f"{name}.xml" if name != "loop" else tmp_path / "loop.xml"
    p.write_text(text)
    t0 = time.process_time()
    line = one_line(capsys, mjrotor([*RUN, "--scene", str(p)]))
    assert needle in line and str(p) in line, line
    assert time.process_time() - t0 < 5.0
    from mjrotor.world.scene import load_scene

    with pytest.raises(InputError) as info:
        load_scene(p)
    assert "\n" not in str(info.value)


def test_a_huge_scene_file_is_refused_from_its_size(tmp_path, capsys):
    p = tmp_path / "huge.xml"
    with open(p, "wb") as fh:
        fh.truncate(3 * 1024**3)  # sparse: nothing is written, and nothing may be read
    line = one_line(capsys, mjrotor([*RUN, "--scene", str(p)]))
    assert "refused: the file is larger than the limit of 16,777,216 bytes (MJROTOR_SCENE_MAX_BYTES)" in line


def test_many_bodies_are_refused_before_mujoco(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("MJROTOR_SCENE_MAX_BODIES", "50")
    p = tmp_path / "bodies.xml"
    p.write_text("<mujoco><worldbody>" + "".join(f'<body pos="{i} 0 0"><geom size="0.1"/></body>'
                                                 for i in range(51)) + "</worldbody></mujoco>")
    assert "at least 51 bodies (replicas counted), more than the 50" in one_line(capsys, mjrotor([*RUN, "--scene",
                                                                                               str(p)]))


def test_overlapping_geoms_that_overflow_mujocos_arena_are_one_line(tmp_path, capsys):
    """What 20,000 small bodies did mid-flight (mujoco.FatalError: mj_stackAlloc, a traceback)."""
    p = tmp_path / "crowd.xml"
    p.write_text('<mujoco><size memory="1M"/><worldbody><geom type="plane" size="5 5 0.1"/>' + "".join(
        f'<body pos="{i % 40 * 0.03} {i // 40 * 0.03} 0.02"><geom size="0.02"/></body>' for i in range(1600))
        + "</worldbody></mujoco>")
    line = one_line(capsys, mjrotor([*RUN, "--scene", str(p), "--spawn", "0,0,0.5"]))
    assert "MuJoCo cannot" in line and ("contacts" in line or "memory" in line), line


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="FIFOs")
def test_fifos_are_refused_by_every_reader(tmp_path, capsys):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    (tmp_path / "inc.xml").write_text('<mujoco><include file="fifo"/></mujoco>')
    (tmp_path / "mesh.xml").write_text('<mujoco><asset><mesh name="m" file="fifo"/></asset></mujoco>')
    (tmp_path / "sweep.yaml").symlink_to(fifo)
    (tmp_path / "v.yaml").symlink_to(fifo)
    (tmp_path / "w.yaml").symlink_to(fifo)
    cases = [
        ([*RUN, "--scene", str(fifo)], "is a FIFO (named pipe); expected an MJCF file"),
        ([*RUN, "--scene", str(tmp_path / "inc.xml")], "included file"),
        ([*RUN, "--scene", str(tmp_path / "mesh.xml")], "<mesh> file"),
        (["import", "px4", str(fifo), *BODY_ARGS], "is a FIFO (named pipe)"),
        (["props", "fit", str(fifo)], "is a FIFO (named pipe); expected a CSV file"),
        (["run", str(fifo), "--no-record"], "is a FIFO (named pipe)"),
        (["sweep", str(tmp_path / "sweep.yaml"), "--out", str(tmp_path / "o")], "is a FIFO (named pipe)"),
        ([*RUN, "--vehicles", str(tmp_path / "v.yaml")], "is a FIFO (named pipe)"),
        ([*RUN, "--wind", str(tmp_path / "w.yaml")], "is a FIFO (named pipe)"),
    ]
    for argv, needle in cases:
        t0 = time.perf_counter()  # wall time: a read blocked on a FIFO uses no CPU
        line = one_line(capsys, mjrotor(argv))
        assert needle in line, (argv, line)
        assert time.perf_counter() - t0 < 60.0, argv  # refused at once (a blocking read would never end)


def test_no_library_warning_before_the_error(tmp_path, capsys):
    """MuJoCo's 'XML contains a NaN' and its decoder warning used to come before the one line."""
    log = Path.cwd() / "MUJOCO_LOG.TXT"  # where MuJoCo appends its warnings unless a handler takes them

    def log_state() -> tuple[int, int] | None:
        return (log.stat().st_size, log.stat().st_mtime_ns) if log.exists() else None

    before = log_state()
    (tmp_path / "nan.xml").write_text('<mujoco><worldbody><site name="s" pos="nan 0 1"/></worldbody></mujoco>')
    line = one_line(capsys, mjrotor([*RUN, "--scene", str(tmp_path / "nan.xml"), "--spawn", "s"]))
    assert "site 's' of scene" in line and "not a finite position" in line  # named as such
    assert "MuJoCo cannot load it" in one_line(capsys, mjrotor([*RUN, "--scene", "/etc/passwd"]))
    assert log_state() == before  # nothing appended


def test_px4_parameters_out_of_range_are_one_line(tmp_path, capsys):
    p = tmp_path / "x.params"
    p.write_text("1\t1\tCA_AIRFRAME\t0\t6\n1\t1\tCA_ROTOR_COUNT\t4\t6\n" + "".join(
        f"1\t1\tCA_ROTOR{i}_P{a}\t{v}\t9\n" for i in range(4) for a, v in (("X", 1e300 if i == 0 else 0.1 * i),
                                                                          ("Y", 0.1 * i)))
        + "".join(f"1\t1\tCA_ROTOR{i}_KM\t0.05\t9\n" for i in range(4)))
    code = mjrotor(["import", "px4", str(p), *BODY_ARGS, "-o", str(tmp_path / "a.yaml")])
    line = one_line(capsys, code)
    assert "CA_ROTOR0_PX" in line or "rotor" in line, line


# ---------------------------------------------------------------------------------------------
# ULogs


def ulog_messages(*messages: tuple[bytes, bytes]) -> bytes:
    out = b"ULog\x01\x12\x35\x01" + struct.pack("<Q", 0)
    for kind, body in messages:
        out += struct.pack("<HB", len(body), kind[0]) + body
    return out


def test_a_37_byte_ulog_ends_at_once(tmp_path, capsys):
    p = tmp_path / "short.ulg"
    p.write_bytes(SAMPLE_ULOG.read_bytes()[:37])
    t0 = time.process_time()
    assert "not a readable ULog file: cut" in one_line(capsys, mjrotor(["import", "px4", str(p), *BODY_ARGS]))
    assert time.process_time() - t0 < 5.0


def test_zeros_after_a_ulog_header_end_at_once(tmp_path, capsys):
    p = tmp_path / "zeros.ulg"
    with open(p, "wb") as fh:
        fh.write(SAMPLE_ULOG.read_bytes()[:16])
        fh.truncate(20 * 1024**2)
    t0 = time.process_time()
    line = one_line(capsys, mjrotor(["import", "px4", str(p), *BODY_ARGS]))
    assert "damaged: a message of type 0x00 and 0 bytes at byte 16" in line
    assert time.process_time() - t0 < 5.0


def test_ulog_size_cap(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("MJROTOR_ULOG_MAX_BYTES", "1000")
    line = one_line(capsys, mjrotor(["import", "px4", str(SAMPLE_ULOG), *BODY_ARGS]))
    assert "refused: the file is larger than the limit of 1,000 bytes (MJROTOR_ULOG_MAX_BYTES)" in line


def test_nested_ulog_formats_are_refused_before_pyulog_expands_them(tmp_path):
    from mjrotor.interop.ulogfile import open_ulog

    p = tmp_path / "nested.ulg"
    p.write_bytes(ulog_messages((b"B", bytes(40)), (b"F", b"t0:uint64_t timestamp;uint8_t[255] a"),
                                (b"F", b"t1:uint64_t timestamp;t0[255] b"), (b"F", b"t2:uint64_t timestamp;t1[255] c"),
                                (b"A", b"\x00\x01\x00t2")))
    t0 = time.process_time()
    with pytest.raises(InputError, match="expands to more than 20,000 fields"):
        open_ulog(p)
    assert time.process_time() - t0 < 2.0
    p.write_bytes(ulog_messages((b"F", b"t0:uint64_t timestamp;t0 self"), (b"A", b"\x00\x01\x00t0")))
    with pytest.raises(InputError, match="contains itself"):
        open_ulog(p)


def test_ulog_appended_offsets_outside_the_file_are_refused(tmp_path):
    from mjrotor.interop.ulogfile import open_ulog

    flags = bytes(16) + struct.pack("<3Q", 10**12, 0, 0)
    p = tmp_path / "appended.ulg"
    p.write_bytes(ulog_messages((b"B", flags), (b"I", b"\x0bchar[1] a x")))
    with pytest.raises(InputError, match="appended data is said to start at byte 1,000,000,000,000"):
        open_ulog(p)


def test_a_cut_ulog_imports_with_a_note_and_stdout_stays_yaml(tmp_path, capfd):
    p = tmp_path / "cut.ulg"
    raw = SAMPLE_ULOG.read_bytes()
    p.write_bytes(raw[: len(raw) // 2])
    assert mjrotor(["import", "px4", str(p), *BODY_ARGS]) == 0
    out, err = capfd.readouterr()
    data = yaml.safe_load(out)  # stdout holds only the airframe (pyulog's prints never reach it)
    assert isinstance(data, dict) and "rotors" in data
    assert "File corruption" not in out and "note:" in err and "read up to byte 13,493 of 13,509" in err


def test_ulog_mutations_end_quickly(tmp_path):
    """Seeded mutations of the shipped log (13 of 1,000 made pyulog loop for ever): each ends, in
    well under a second, with a ULog or an InputError."""
    import random
    import warnings

    from mjrotor.interop.ulogfile import open_ulog

    raw = SAMPLE_ULOG.read_bytes()
    rng = random.Random(26)
    p = tmp_path / "m.ulg"
    worst = 0.0
    for _ in range(150):
        b = bytearray(raw)
        for _ in range(rng.randint(1, 12)):
            b[rng.randrange(16, len(b))] = rng.randrange(256)
        p.write_bytes(bytes(b[: rng.randrange(17, len(b) + 1)]) if rng.random() < 0.5 else bytes(b))
        t0 = time.process_time()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                open_ulog(p, header_only=rng.random() < 0.5)
            except InputError as exc:
                assert "\n" not in str(exc)
        worst = max(worst, time.process_time() - t0)
    assert worst < 1.0


# ---------------------------------------------------------------------------------------------
# sizes and counts


def test_vehicle_count_is_bounded(capsys):
    t0 = time.process_time()
    assert "--vehicles 100,000: at most 256 vehicles" in one_line(capsys, mjrotor([*RUN, "--vehicles", "100000"]))
    assert time.process_time() - t0 < 2.0


@pytest.mark.parametrize("value", ["inf", "1e400", "-1", "abc"])
def test_run_memory_override_is_checked(capsys, monkeypatch, value):
    monkeypatch.setenv("MJROTOR_MAX_RUN_MEMORY", value)
    line = one_line(capsys, mjrotor(RUN))
    assert f"MJROTOR_MAX_RUN_MEMORY={value!r}: expected a whole number >= 1" in line


def test_sweep_grids_are_linear_and_bounded(tmp_path, capsys):
    from mjrotor.sweep import load_sweep

    def grids(n: int) -> Path:
        p = tmp_path / f"g{n}.yaml"
        p.write_text("airframes: [x4]\nscenarios: [hover]\ngrids:\n" + "".join(
            f"  - {{name: g{i}, airframes: [x4, h6], scenarios: [hover]}}\n" for i in range(n)))
        return p

    def cpu(p: Path) -> float:
        best = math.inf
        for _ in range(2):
            t0 = time.process_time()
            load_sweep(p)
            best = min(best, time.process_time() - t0)
        return best

    small, large = cpu(grids(100)), cpu(grids(800))
    assert large < 16 * small + 0.2, (small, large)  # linear: 8x; quadratic (names.count, a glob each): ~64x
    line = one_line(capsys, mjrotor(["sweep", str(grids(1001)), "--out", str(tmp_path / "o")]))
    assert "refused: 1,001 sub-grids, more than the 1,000" in line
    big = tmp_path / "big.yaml"
    big.write_text("airframes: [x4]\nscenarios: [hover]\n" + "#" * (1024**2))
    assert "larger than the limit of 1,048,576 bytes (MJROTOR_SWEEP_MAX_BYTES)" in one_line(
        capsys, mjrotor(["sweep", str(big), "--out", str(tmp_path / "o")]))


def test_a_lost_airframe_control_is_said_without_rotor_none():
    from types import SimpleNamespace

    from mjrotor.control.allocator import Allocator

    def text(failed):
        fake = SimpleNamespace(name="coax2", failed=failed, rows=[2], lost=("Tpsi",), active=[0, 1], rank=1)
        return Allocator.loss_message(fake)  # type: ignore[arg-type]

    assert text(()).startswith("coax2 cannot be controlled: its 2 rotors cannot set ")
    assert text((3,)).startswith("coax2 with rotor 4 failed cannot be controlled: the 2 rotors left")
    assert text((0, 3)).startswith("coax2 with rotors 1, 4 failed")
    assert "none" not in text(()).split("(")[0]


# ---------------------------------------------------------------------------------------------
# environments (item 8 of the review)


ENV_REFUSED = [
    ({"start_spread": 1e6}, "start_spread: expected a number in [0, 10]"),
    ({"randomize": {"mass": (1e-300, 1e-300)}}, "randomize.mass: factors in [0.1, 10]"),
    ({"randomize": {"inertia": (1e-300, 1e-300)}}, "randomize.inertia: factors in [0.1, 10]"),
    ({"randomize": {"b": (1e300, 1e300)}}, "randomize.b: factors in [0.1, 10]"),
    ({"randomize": {"d": (1e300, 1e300)}}, "randomize.d: factors in [0.1, 10]"),
    ({"randomize": {"motor_time_constant": (1e-300, 1e-300)}}, "randomize.motor_time_constant: factors in"),
    ({"randomize": {"wind": (0, 1e9)}}, "randomize.wind: at most 50 m/s"),
    ({"episode_s": 1e300}, "episode_s: expected a number in (0, 1e+09] s"),
    ({"physics_hz": 1e9}, "physics_hz: expected a number in [25, 100000] Hz"),
    ({"physics_hz": 25.0, "action_hz": 25.0}, "shorter than the physics step"),
    ({"action_hz": 10.0}, "action_hz: expected a number in [25, 10000] Hz"),
    ({"foo": 1}, "unknown argument 'foo'"),
    ({"task": ["hover"]}, "task: expected one of hover, waypoints, track (a string)"),
    ({"action": 3}, "action: expected one of rotors, ctbr, cta (a string)"),
    ({"airframe": 3.5}, "airframe: expected a shipped name"),
]


@pytest.mark.parametrize("kwargs, needle", ENV_REFUSED)
def test_environment_arguments_are_checked(kwargs, needle):
    from mjrotor.envs import RotorEnv

    with pytest.raises(InputError) as info:
        RotorEnv(**kwargs)
    assert needle in str(info.value) and "\n" not in str(info.value)


@pytest.mark.parametrize("num_envs, needle", [(10**7, "num_envs=10,000,000: about"), (True, "got True"),
                                              (0, "got 0"), (2.0, "got 2.0")])
def test_num_envs_is_a_whole_number_within_memory(num_envs, needle):
    from mjrotor.envs import RotorVectorEnv

    t0 = time.process_time()
    with pytest.raises(InputError, match=needle.replace("(", r"\(")):
        RotorVectorEnv(num_envs=num_envs)
    assert time.process_time() - t0 < 2.0


def test_seeds_and_actions_are_checked():
    from mjrotor.envs import RotorEnv, RotorVectorEnv

    env = RotorEnv()
    for seed, needle in [(2**70, "seed: expected a whole number in [0, 2**64 - 1]"), (-1, "in [0, 2**64"),
                         (True, "got True"), (1.5, "got 1.5")]:
        with pytest.raises(InputError, match=needle.replace("[", r"\[").replace("*", r"\*")):
            env.reset(seed=seed)
    env.reset(seed=2**64 - 1)  # the largest seed a single environment takes
    env.reset(seed=0)
    for action, needle in [({"a": 1}, "got dict"), (np.array([1j, 0, 0, 0]), "complex numbers"),
                           ("abcd", "got str"), (["a", "b", "c", "d"], "strings"), ([[1, 2], [3]], "inhomogeneous"),
                           (np.zeros(4, dtype=bool), "booleans"), (None, "NoneType")]:
        with pytest.raises(InputError, match=needle):
            env.step(action)
    vec = RotorVectorEnv(num_envs=2)
    with pytest.raises(InputError, match=r"2\*\*64 - 2"):
        vec.reset(seed=2**64 - 1)  # world 1's key would wrap


def test_accepted_extremes_give_finite_numbers():
    """The corners of the accepted ranges (item 8: NaN in final_obs and position_error for accepted
    arguments): every observation, reward, error and final observation stays finite under
    bang-bang actions."""
    from mjrotor.envs import RotorVectorEnv

    corner = {k: (0.1, 10.0) for k in ("mass", "inertia", "b", "d", "motor_time_constant")}
    env = RotorVectorEnv(num_envs=16, airframe="h6", action="rotors", start_spread=10.0,
                         randomize={**corner, "wind": (0.0, 50.0)})
    env.reset(seed=3)
    rng = np.random.default_rng(0)
    for k in range(80):
        a = rng.choice([-1.0, 1.0], size=env.action_space.shape)
        obs, reward, term, trunc, info = env.step(a)
        for v in (obs, reward, info["position_error"], info.get("final_obs", obs)):
            assert np.isfinite(v).all(), k
