"""Install mjrotor's force model as MuJoCo's physics callbacks: compiled C, or Python without a compiler.

MuJoCo calls ``mjcb_passive``, ``mjcb_act_dyn`` and ``mjcb_act_gain`` at every stage of its
integrator, which is what keeps state-dependent forces exact under RK4. ``forces.c`` is compiled
once per MuJoCo version with the system C compiler (``$CC``, else ``cc``, ``gcc`` or ``clang``)
against the headers the mujoco wheel ships, and cached (``$MJROTOR_CACHE``, else
``$XDG_CACHE_HOME/mjrotor``, else ``~/.cache/mjrotor``). It needs nothing from MuJoCo's library
at link time: the callbacks read the model and data structs only.

Without a compiler (or with ``MJROTOR_NATIVE=0``) the same model runs as Python callbacks
(:mod:`mjrotor.physics.forcemodel`): the results are the same (tested to 1e-12), but each step
costs tens of microseconds more, and ``mujoco.batch`` refuses Python callbacks, so a batch
then steps its vehicles one after another in Python.

The callbacks are global to the process. Installing them is refused if another library has
installed its own (mjrotor would silently replace them otherwise); for models without mjrotor's
parameters they do nothing.
"""

from __future__ import annotations

import contextlib
import ctypes
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
import threading
from dataclasses import dataclass
from pathlib import Path

import mujoco

from . import forcemodel

SOURCE = Path(__file__).with_name("forces.c")
_lock = threading.Lock()


@dataclass(frozen=True)
class Backend:
    """The installed force model: ``"c"`` (compiled) or ``"python"``; why, when Python."""

    kind: str
    library: Path | None = None
    reason: str = ""

    @property
    def batch_capable(self) -> bool:
        """mujoco.batch runs only C callbacks."""
        return self.kind == "c"


_backend: Backend | None = None
_keep: list = []  # the ctypes library and functions, alive while installed


def cache_dir() -> Path:
    env = os.environ.get("MJROTOR_CACHE")
    if env:
        return Path(env)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "mjrotor"


def _include_dir() -> Path:
    return Path(mujoco.__file__).resolve().parent / "include"


def _compiler() -> str | None:
    for name in (os.environ.get("CC"), "cc", "gcc", "clang"):
        if name and shutil.which(name):
            return name
    return None


def _library_path(compiler: str) -> Path:
    key = hashlib.sha256()
    key.update(SOURCE.read_bytes())
    key.update(mujoco.__version__.encode())
    key.update(compiler.encode())
    key.update(sys.platform.encode())
    suffix = ".dylib" if sys.platform == "darwin" else ".so"
    return cache_dir() / f"mjrotor_forces_{mujoco.__version__}_{key.hexdigest()[:16]}{suffix}"


def _compile(compiler: str, target: Path) -> None:
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=target.name + ".", suffix=".part", dir=target.parent)
    os.close(fd)
    flags = ["-O2", "-shared", "-fPIC", "-std=c99", "-fno-fast-math"]
    cmd = [compiler, *flags, f"-I{_include_dir()}", "-o", tmp, str(SOURCE), "-lm"]
    try:
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
        if done.returncode != 0:
            raise OSError(f"{compiler} failed: {done.stderr.strip()[:500]}")
        os.replace(tmp, target)  # atomic: concurrent processes each compile and one wins
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def _load_c() -> tuple[ctypes.CDLL, Path]:
    compiler = _compiler()
    if compiler is None:
        raise OSError("no C compiler found (set CC, or install cc/gcc/clang)")
    path = _library_path(compiler)
    if not path.exists():
        _compile(compiler, path)
    lib = ctypes.CDLL(str(path))
    layout = (ctypes.c_double * 8)()
    lib.mjrotor_layout(layout)
    expected = (
        forcemodel.MAGIC,
        forcemodel.LAYOUT_VERSION,
        forcemodel.BLOCK_HEADER,
        forcemodel.VEH_HEADER,
        forcemodel.ROTOR_SIZE,
        forcemodel.MOTOR_PRM_MAGIC,
        8.0,
        forcemodel.M_DRAG_PER_J,
    )
    if tuple(layout[:8]) != expected:
        raise OSError(f"{path.name}: parameter layout {tuple(layout[:8])} differs from forcemodel's {expected}")
    return lib, path


def _check_free(getter, ours) -> None:
    current = getter()
    if current is not None and all(current is not o and current != o for o in ours):
        raise RuntimeError(
            "another MuJoCo physics callback is installed in this process; mjrotor's force model would replace it"
        )


def install() -> Backend:
    """Install the force model's callbacks (once per process); returns the backend in use."""
    global _backend
    with _lock:
        if _backend is not None:
            return _backend
        reason = ""
        lib = None
        if os.environ.get("MJROTOR_NATIVE", "1") != "0":
            try:
                lib, path = _load_c()
            except OSError as exc:
                reason = str(exc)
        else:
            reason = "MJROTOR_NATIVE=0"
        funcs: tuple
        if lib is not None:
            funcs = (lib.mjrotor_passive, lib.mjrotor_act_dyn, lib.mjrotor_act_gain)
            backend = Backend("c", path)
        else:
            funcs = (forcemodel.python_passive, forcemodel.python_act_dyn, forcemodel.python_act_gain)
            backend = Backend("python", None, reason)
            print(
                f"mjrotor: the force model runs as Python callbacks ({reason}); results are the same, "
                "runs are slower",
                file=sys.stderr,
            )
        for getter, _func in zip(
            (mujoco.get_mjcb_passive, mujoco.get_mjcb_act_dyn, mujoco.get_mjcb_act_gain), funcs, strict=True
        ):
            _check_free(getter, funcs)
        mujoco.set_mjcb_passive(funcs[0])
        mujoco.set_mjcb_act_dyn(funcs[1])
        mujoco.set_mjcb_act_gain(funcs[2])
        _keep[:] = [lib, *funcs]
        _backend = backend
        return backend


@contextlib.contextmanager
def python_callbacks():
    """Run the Python form of the force model for a while (tests compare it with the C form)."""
    previous = (mujoco.get_mjcb_passive(), mujoco.get_mjcb_act_dyn(), mujoco.get_mjcb_act_gain())
    mujoco.set_mjcb_passive(forcemodel.python_passive)
    mujoco.set_mjcb_act_dyn(forcemodel.python_act_dyn)
    mujoco.set_mjcb_act_gain(forcemodel.python_act_gain)
    try:
        yield
    finally:
        mujoco.set_mjcb_passive(previous[0])
        mujoco.set_mjcb_act_dyn(previous[1])
        mujoco.set_mjcb_act_gain(previous[2])


def uninstall() -> None:
    """Remove mjrotor's callbacks (tests; a process that hands MuJoCo to other code)."""
    global _backend
    with _lock:
        mujoco.set_mjcb_passive(None)
        mujoco.set_mjcb_act_dyn(None)
        mujoco.set_mjcb_act_gain(None)
        _keep.clear()
        _backend = None
