"""The compiled force model: the struct offsets it reads, its threads, its disk cache and first-use line,
and input validated before anything compiles."""

from __future__ import annotations

import ctypes
import os
import shutil
import subprocess
import sys
import types
from pathlib import Path

import mujoco
import numba
import numpy as np
import pytest
from mujoco import batch as mjbatch
from mujoco import rollout
from test_forces import uneven_commands, uneven_start, with_everything

from mjrotor.model.airframe import parse_airframe
from mjrotor.physics import forces
from mjrotor.physics.engine import STATE_SPEC, Simulator
from mjrotor.physics.mjstruct import data_offsets, model_offsets
from mjrotor.util import jit
from mjrotor.util.errors import SimulationError

TESTS = Path(__file__).resolve().parent


def everything_model() -> mujoco.MjModel:
    return Simulator(parse_airframe(with_everything("h6"), source="<test>"), ground=0.0).model


def test_struct_offsets_read_the_fields_of_a_model_they_were_not_found_on():
    """Found on scratch models, the offsets read an engine model's and its data's fields: each
    pointer slot holds the array's address, the scalars hold their values."""
    m = everything_model()
    d = mujoco.MjData(m)
    d.time = 0.3125
    for name, off in zip(forces.DATA_FIELDS, data_offsets(*forces.DATA_FIELDS), strict=True):
        if name == "time":
            assert ctypes.c_double.from_address(d._address + off).value == 0.3125
        else:
            assert getattr(d, name).size > 0
            assert ctypes.c_uint64.from_address(d._address + off).value == getattr(d, name).ctypes.data, name
    values = dict(zip(forces.MODEL_FIELDS, model_offsets(*forces.MODEL_FIELDS), strict=True))
    assert ctypes.c_int64.from_address(m._address + values.pop("nnumeric")).value == m.nnumeric == 1
    assert ctypes.c_int64.from_address(m._address + values.pop("nuserdata")).value == m.nuserdata
    assert ctypes.c_double.from_address(m._address + values.pop("opt.timestep")).value == m.opt.timestep
    names = ctypes.c_uint64.from_address(m._address + values.pop("names")).value
    assert ctypes.string_at(names, len(m.names)) == m.names
    for name, off in values.items():
        assert ctypes.c_uint64.from_address(m._address + off).value == getattr(m, name).ctypes.data, name


def test_a_field_that_cannot_be_located_is_refused_in_one_line():
    with pytest.raises(SimulationError, match=r"cannot locate mjData\.no_such_field .*no such field") as info:
        data_offsets("no_such_field")
    assert "\n" not in str(info.value)


def test_the_compiled_callbacks_give_identical_arrays_on_1_and_2_threads():
    """mujoco.batch and mujoco.rollout run the callbacks on their threads: 4 vehicles of uneven
    starts and commands, every term on, wind in userdata, equal bit for bit on 1 and 2 threads
    and between the two."""
    forces.install()
    af = parse_airframe(with_everything("x4"), source="<test>")
    sim = Simulator(af, ground=0.0)
    m, B, n = sim.model, 4, 300
    starts, controls = [], []
    rng = np.random.default_rng(5)
    for b in range(B):
        state, w = uneven_start(af, rates=tuple(rng.normal(size=3)), height=0.2 + 0.3 * b)
        sim.set_state(state)
        starts.append(sim._state[0].copy())
        ctrl = np.tile(uneven_commands(af, w * (1 + 0.01 * b)), (n, 1))
        ud = np.column_stack([np.arange(n) * sim.dt, np.tile(rng.normal(scale=3, size=9), (n, 1))])
        controls.append(np.concatenate([ctrl, ud], axis=1))
    control = np.ascontiguousarray(np.stack(controls))
    spec = int(mujoco.mjtState.mjSTATE_CTRL | mujoco.mjtState.mjSTATE_USERDATA)

    def through_batch(nthread: int) -> np.ndarray:
        bt = mjbatch.Batch(m, B, nthread=nthread)
        bt.reset(stage=mujoco.mjtStage.mjSTAGE_NONE)
        rows = np.stack(starts)
        bt.bind("time")[:] = rows[:, 0]
        bt.bind("qpos")[:] = rows[:, 1 : 1 + m.nq]
        bt.bind("qvel")[:] = rows[:, 1 + m.nq : 1 + m.nq + m.nv]
        bt.bind("act")[:] = rows[:, 1 + m.nq + m.nv :]
        return bt.rollout(n, control, control_spec=spec, record=(STATE_SPEC,))[STATE_SPEC]

    def through_rollout(nthread: int) -> np.ndarray:
        full = mujoco.mjtState.mjSTATE_FULLPHYSICS
        inits = []
        d = mujoco.MjData(m)
        for row in starts:
            mujoco.mj_resetData(m, d)
            mujoco.mj_setState(m, d, row, STATE_SPEC)
            init = np.empty(mujoco.mj_stateSize(m, full))
            mujoco.mj_getState(m, d, init, full)
            inits.append(init)
        state, _ = rollout.rollout([m] * B, [mujoco.MjData(m) for _ in range(nthread)], np.stack(inits), control,
                                   control_spec=spec, nstep=n, persistent_pool=False)
        return state[..., : mujoco.mj_stateSize(m, STATE_SPEC)]

    one = through_batch(1)
    assert np.array_equal(one, through_batch(2))
    assert np.array_equal(through_rollout(1), through_rollout(2))
    assert np.array_equal(one, through_rollout(2))
    assert np.abs(one[:, -1, 1:4] - one[:, 0, 1:4]).max() > 1e-3  # they flew
    assert not np.array_equal(one[0, :, 1:], one[1, :, 1:])  # and differently


FIRST_USE = """
import mjrotor
from mjrotor.physics.engine import Simulator
from mjrotor.types.commands import HeldCommands
af = mjrotor.load_airframe("x4")
Simulator(af).run(HeldCommands.constant(mjrotor.hover_allocation(af).omega2, 0.01), 0.01)
"""


def test_a_cold_compile_is_announced_once_and_cached(tmp_path):
    """With an empty numba cache the force model compiles, and the process says so, once; the
    next process loads it from the cache (the callbacks too) and says nothing."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    first = subprocess.run([sys.executable, "-c", FIRST_USE], env=env, capture_output=True, text=True, timeout=600)
    assert first.returncode == 0, first.stderr
    what, seconds = jit.DEFAULT_FIRST_USE
    assert first.stderr.splitlines() == [jit.first_use_line(what, seconds)]
    cached = {p.name.split("-")[0] for p in (tmp_path / "cache").rglob("*.nbi")}
    assert {f"forces._compile.locals.{f}" for f in ("passive", "act_dyn", "act_gain")} <= cached
    second = subprocess.run([sys.executable, "-c", FIRST_USE], env=env, capture_output=True, text=True, timeout=600)
    assert second.returncode == 0 and second.stderr == "", second.stderr


@pytest.mark.parametrize("case", ["airframe", "world"])
def test_bad_input_is_one_line_and_compiles_nothing(tmp_path, case):
    """A bad airframe file; a bad scenario parameter of a flight in a world (whose engine is built
    before the scenario is checked): one line, exit 2, and an empty numba cache."""
    bad = tmp_path / "bad.yaml"
    text = (TESTS.parent / "airframes" / "x4.yaml").read_text().replace("\nmass: 0.5", "\nmass: -0.5", 1)
    bad.write_text(text)
    line = next(i for i, row in enumerate(text.splitlines(), 1) if row.startswith("mass: -0.5"))
    args, expected = {
        "airframe": ([str(bad)], f"bad.yaml:{line}: mass:"),
        "world": (["h6", "--scene", "room", "--scenario", "track", "--param", "waypoints=1,2"], "waypoint 1:"),
    }[case]
    cache = tmp_path / "cache"
    done = subprocess.run([sys.executable, "-m", "mjrotor", "run", *args, "--no-record"], capture_output=True,
                          text=True, timeout=300, env={**os.environ, "NUMBA_CACHE_DIR": str(cache)})
    assert done.returncode == 2
    lines = done.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and expected in lines[0], done.stderr
    assert not list(cache.rglob("*.nbi"))  # nothing was compiled


def test_an_environment_is_announced_as_the_learning_environment(capsys):
    """The first-use line names what the code asking for the compile is: a compile called from
    mjrotor.envs is the learning environment's (a fresh function stands for its kernels); another
    library's compile is not announced."""
    def in_module(source: str, module: str) -> types.FunctionType:
        return types.FunctionType(compile(source, f"<{module}>", "exec").co_consts[0], {"__name__": module})

    import mjrotor.envs.fleet  # noqa: F401  (numba names a function's module from sys.modules)

    caller = in_module("def step(f):\n    return f(1.0)\n", "mjrotor.envs.fleet")
    kernel = in_module("def kernel(x):\n    return x + 1.0\n", "mjrotor.envs.fleet")
    others = in_module("def theirs(x):\n    return x + 2.0\n", "someone_else")
    before = jit._first_compile.announced
    jit._first_compile.announced = False
    try:
        assert numba.njit(others)(1.0) == 3.0  # another library's numba code: not mjrotor's to announce
        assert capsys.readouterr().err == ""
        assert caller(numba.njit(kernel)) == 2.0
    finally:
        jit._first_compile.announced = before
    what, seconds = next((w, s) for prefix, w, s in jit.FIRST_USE if prefix == "mjrotor.envs")
    assert capsys.readouterr().err.splitlines() == [jit.first_use_line(what, seconds)]



def test_a_compiled_functions_cache_key_covers_the_modules_it_calls_into(tmp_path, monkeypatch):
    """numba keys a cached function on its own file only; mjrotor's key adds every mjrotor module
    that file imports (the environments' kernel carries control.inner's compiled loops inside it:
    an edited inner.py must not leave a stale kernel in the cache)."""
    from mjrotor.envs import kernel

    stamp = kernel.step_chunk._cache._impl.locator.get_source_stamp()
    assert stamp[1] == jit.source_digest(Path(kernel.__file__).resolve())

    def digests(root: Path) -> tuple[str, str]:  # the kernel's and util/constants.py's, in a copy at root
        monkeypatch.setattr(jit, "PACKAGE", root)
        for f in (jit._imports, jit._source, jit.source_digest):
            f.cache_clear()
        return jit.source_digest(root / "envs" / "kernel.py"), jit.source_digest(root / "util" / "constants.py")

    copy = tmp_path / "mjrotor"
    shutil.copytree(jit.PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    try:
        before = digests(copy)
        assert before[0] == stamp[1]  # the digest does not depend on where the package lies
        inner = copy / "control" / "inner.py"
        inner.write_text(inner.read_text() + "\n# an edit\n")
        after = digests(copy)
        assert after[0] != before[0] and after[1] == before[1]  # constants.py imports nothing that changed
    finally:
        monkeypatch.undo()
        for f in (jit._imports, jit._source, jit.source_digest):
            f.cache_clear()
