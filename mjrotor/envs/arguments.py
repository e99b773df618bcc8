"""The environments' arguments, checked before a world is built: types, ranges with finite
dynamics, a bounded episode, memory for the worlds, seeds numpy can take, real-valued actions.

Every argument a caller can pass to :class:`~mjrotor.envs.single.RotorEnv` and
:class:`~mjrotor.envs.vector.RotorVectorEnv` (``gymnasium.make`` and ``make_vec`` alike) is
checked here, so that a bad one is one :class:`~mjrotor.util.errors.InputError` line naming it
(``foo=1``: an unknown argument with a suggestion; ``num_envs=True``, ``task=['hover']``: a type)
and an accepted one flies finite numbers: the frequencies, the duration, the random start and the
randomisation factors are bounded so that no world's state can overflow within an episode, and
the motors' time constants stay longer than the physics step (an explicit integrator diverges
on a lag much shorter than its step).
"""

from __future__ import annotations

import math
import numbers
import os
from collections.abc import Mapping
from typing import Any

import numpy as np

from ..util.envlimit import env_limit
from ..util.errors import InputError
from ..util.suggest import suggest

OPTIONS = ("airframe", "action", "action_hz", "physics_hz", "control_hz", "episode_s", "integrator", "randomize",
           "start_spread")
MAX_ACTION_HZ = 10_000.0
MIN_ACTION_HZ = 25.0  # a world's crash checks run once per action step: at 10 Hz, bang-bang actions at the
# randomisation corners overflowed within one step (NaN); from 25 Hz on they stayed finite (measured,
# x4 o8 hex_tilted h6 (with aerodynamics), every action mode, RK4 and Euler, physics 100-1000 Hz)
MAX_PHYSICS_HZ = 100_000.0
MAX_SUBSTEPS = 10_000  # physics steps per action step: bounded work for one step()
MAX_EPISODE_STEPS = 10**8  # physics steps of one episode (the run command's limit)
MAX_START_SPREAD = 10.0  # the random start's scale: up to +-5 m, +-50 deg roll and pitch beyond 1, +-5 m/s, +-5 rad/s
MAX_ENV_MEMORY = 2 * 1024**3  # bytes the worlds' arrays may take (MJROTOR_MAX_ENV_MEMORY)
BYTES_PER_WORLD = 4_000  # measured (tracemalloc): x4 2.2 kB per world built, 6.2 kB at the peak of a step
BYTES_PER_ROTOR = 300  # and per rotor (o8: 3.6 kB built, 5.0 kB at the peak)
MAX_SEED = 2**64 - 1  # a world's key is seed + i in an unsigned 64-bit integer


def max_env_memory() -> int:
    """The memory limit in force: ``MJROTOR_MAX_ENV_MEMORY`` if set, else :data:`MAX_ENV_MEMORY`."""
    return env_limit("MJROTOR_MAX_ENV_MEMORY", MAX_ENV_MEMORY)


def _is_real(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def _is_whole(value: Any) -> bool:
    return isinstance(value, numbers.Integral) and not isinstance(value, (bool, np.bool_))


def _real(name: str, value: Any, low: float, high: float, *, low_open: bool = False, unit: str = "") -> float:
    if not _is_real(value):
        raise InputError(f"{name}: expected a number, got {_shown(value)}")
    x = float(value)
    below = x <= low if low_open else x < low
    if not math.isfinite(x) or below or x > high:
        side = "(" if low_open else "["
        raise InputError(f"{name}: expected a number in {side}{low:g}, {high:g}]{unit}, got {_shown(value)}")
    return x


def _shown(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def check_num_envs(num_envs: Any, n_rotors: int | None = None) -> int:
    """A whole number >= 1 of worlds whose arrays fit in :func:`max_env_memory`."""
    if not _is_whole(num_envs) or int(num_envs) < 1:
        raise InputError(f"num_envs: expected a whole number >= 1, got {_shown(num_envs)}")
    n = int(num_envs)
    per_world = BYTES_PER_WORLD + BYTES_PER_ROTOR * (n_rotors if n_rotors is not None else 4)
    limit = max_env_memory()
    if n * per_world > limit:
        raise InputError(f"num_envs={n:,}: about {n * per_world / 1024**3:,.1f} GiB for the worlds' arrays, more than "
                         f"the {limit / 1024**3:,.1f} GiB allowed (MJROTOR_MAX_ENV_MEMORY raises it); at most "
                         f"{limit // per_world:,} worlds")
    return n


def check_env_arguments(task: Any, options: Mapping[str, Any]) -> dict[str, Any]:
    """The environment's keyword arguments checked (unknown names, types, ranges); returns them."""
    from .fleet import ACTIONS, INTEGRATORS
    from .tasks import TASKS

    for key in options:
        if key not in OPTIONS:
            raise InputError(f"unknown argument {str(key)[:40]!r}{suggest(str(key), OPTIONS)}; the environments take "
                             f"{', '.join(('task', *OPTIONS, 'render_mode'))}")
    if not isinstance(task, str):
        raise InputError(f"task: expected one of {', '.join(TASKS)} (a string), got {_shown(task)}")
    out = dict(options)
    for key, choices in (("action", ACTIONS), ("integrator", INTEGRATORS)):
        if key in out and not isinstance(out[key], str):
            raise InputError(f"{key}: expected one of {', '.join(choices)} (a string), got {_shown(out[key])}")
    if "airframe" in out:
        from ..model.airframe import Airframe

        if not isinstance(out["airframe"], (str, os.PathLike, Airframe)):
            raise InputError(f"airframe: expected a shipped name, a YAML path or an Airframe, got "
                             f"{_shown(out['airframe'])}")
        if isinstance(out["airframe"], os.PathLike):
            out["airframe"] = os.fspath(out["airframe"])
    action_hz = _real("action_hz", out.get("action_hz", 100.0), MIN_ACTION_HZ, MAX_ACTION_HZ, unit=" Hz")
    physics_hz = _real("physics_hz", out.get("physics_hz", 500.0), MIN_ACTION_HZ, MAX_PHYSICS_HZ, unit=" Hz")
    if physics_hz < action_hz:
        raise InputError(f"physics_hz: {physics_hz:g} Hz is below action_hz {action_hz:g} Hz")
    control = out.get("control_hz")
    if control is not None:
        _real("control_hz", control, MIN_ACTION_HZ, MAX_PHYSICS_HZ, unit=" Hz")
    if physics_hz / action_hz > MAX_SUBSTEPS:
        raise InputError(f"physics_hz / action_hz: {physics_hz:g} / {action_hz:g} is more than {MAX_SUBSTEPS:,} "
                         "physics steps per action step")
    episode_s = _real("episode_s", out.get("episode_s", 5.0), 0.0, 1e9, low_open=True, unit=" s")
    if episode_s * physics_hz > MAX_EPISODE_STEPS:
        raise InputError(f"episode_s: an episode of {episode_s:g} s at physics_hz {physics_hz:g} is "
                         f"{episode_s * physics_hz:.3g} physics steps, more than the {MAX_EPISODE_STEPS:.0e} one "
                         "episode may take; shorten it or lower physics_hz")
    if episode_s * action_hz < 0.5:
        raise InputError(f"episode_s: {episode_s:g} s is shorter than one action step at action_hz {action_hz:g}")
    if "start_spread" in out:
        _real("start_spread", out["start_spread"], 0.0, MAX_START_SPREAD)
    randomize = out.get("randomize")
    if randomize is not None:
        from .randomization import Randomization

        if not isinstance(randomize, (Mapping, Randomization)):
            raise InputError(f"randomize: expected a mapping of parameter -> (low, high), got {_shown(randomize)}")
    return out


def check_fleet(fleet: Any) -> None:
    """What needs the airframe: the motors' shortest time constant (randomised factors included)
    at least one physics step, so that the motor lag integrates stably."""
    af = fleet.airframe
    taus = [t for r in af.rotors for t in (r.propulsion.tau_up, r.propulsion.tau_down) if t > 0]
    taus += [float(t) for t in np.ravel(af.time_constants) if t > 0]
    if not taus:
        return
    low = fleet.randomization.ranges.get("motor_time_constant", (1.0, 1.0))[0]
    shortest = min(taus) * low
    if shortest < fleet.dt:
        scaled = f" x the randomize factor {low:g}" if low != 1.0 else ""
        narrow = " or narrow randomize.motor_time_constant" if scaled else ""
        value = f"{min(taus):g} s{scaled} = {shortest:.3g} s" if scaled else f"{shortest:g} s"
        raise InputError(f"physics_hz: the motors' shortest time constant ({value}) "
                         f"is shorter than the physics step {fleet.dt:.3g} s: raise physics_hz to at least "
                         f"{math.ceil(1.0 / shortest):,} Hz{narrow}")


def check_seed(seed: Any, num_envs: int) -> int | None:
    """None, or a whole number in [0, 2**64 - num_envs] (world i's key is seed + i, 64 bits)."""
    if seed is None:
        return None
    if not _is_whole(seed):
        raise InputError(f"seed: expected a whole number >= 0, got {_shown(seed)}")
    s = int(seed)
    if not 0 <= s <= MAX_SEED + 1 - num_envs:
        raise InputError(f"seed: expected a whole number in [0, 2**64 - {num_envs}], got {_shown(seed)}")
    return s


def check_actions(action: Any) -> np.ndarray:
    """The actions as a float array: real numbers only (no complex, string, object or boolean arrays:
    numpy would drop an imaginary part or fail later with a TypeError). Shape and finiteness are
    the fleet's checks."""
    if isinstance(action, (str, bytes, Mapping)) or action is None:
        raise InputError(f"action: expected an array of numbers in [-1, 1], got {type(action).__name__}")
    try:
        a = np.asarray(action)
    except (ValueError, TypeError) as exc:
        why = " ".join(str(exc).split())[:100]
        raise InputError(f"action: expected an array of numbers in [-1, 1] ({why})") from None
    if a.dtype.kind not in "iuf":
        what = {"c": "complex numbers", "b": "booleans", "U": "strings", "S": "bytes", "O": "objects"}.get(
            a.dtype.kind, f"dtype {a.dtype}")
        raise InputError(f"action: expected real numbers in [-1, 1], got an array of {what}")
    return a.astype(float, copy=False)
