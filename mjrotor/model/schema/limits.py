"""Limits an airframe spec must keep, each with its reason.

* Names (airframe, rotors): :data:`NAME_PATTERN` - letters, digits and ``_ - .``, starting with a
  letter, digit or ``_``, at most 64 characters. Names reach the MJCF (XML attributes), MuJoCo's
  name tables and file names; this set needs no escaping anywhere and cannot name a path.
* Rotors: at most :data:`MAX_ROTORS` (256) per airframe. The largest multirotors flown have
  18-36 rotors (e.g. Volocopter 2X: 18); 256 leaves room for distributed-propulsion studies
  while keeping the allocator, Gamma_B and a recording small. ``MJROTOR_MAX_ROTORS`` raises it
  (loading and the MJCF are linear in the number of rotors; 10,000 load in well under 5 s).
* MuJoCo's compiler refuses a moving body with mass or a principal inertia below
  ``mjMINVAL`` (1e-15) and a full inertia whose eigen-decomposition breaks A + B >= C; a geom of
  zero size (an arm of zero length is not drawn). mjrotor checks each first, with the field path.
* Numbers have physical ranges wide enough for any multirotor and narrow enough that everything
  derived from them (omega^2, b omega^2, hover speeds) stays finite: omega_max <= 1e5 rad/s
  (omega^2 <= 1e10, MuJoCo's mjMAXVAL for any value in its state).
"""

from __future__ import annotations

import mujoco

from ...util.envlimit import env_limit

NAME_PATTERN = r"^[A-Za-z0-9_][A-Za-z0-9_.\-]{0,63}$"
NAME_RULE = "letters, digits, _ - . only, at most 64 characters, not starting with - or ."
MAX_ROTORS = 256
MJ_MINVAL = float(mujoco.mjMINVAL)  # 1e-15: MuJoCo's minimum mass and principal inertia
MJ_MAXVAL = float(mujoco.mjMAXVAL)  # 1e10: MuJoCo's largest value in qpos/qvel/qacc (mj_checkPos/Vel/Acc)
MIN_ROTOR_SEPARATION_M = 1e-6

MAX_OMEGA = 1e5  # rad/s (955,000 rpm): omega^2 = 1e10 = mjMAXVAL
MAX_MASS = 1e5  # kg
MAX_INERTIA = 1e6  # kg m^2
MAX_LENGTH = 1e3  # m: arm length, rotor coordinates, coax spacing
MAX_B = 10.0  # N s^2: a 3 m propeller has b ~ 1
MAX_D = 10.0  # N m s^2
MIN_TIMESTEP = 1e-6  # s: a 1 MHz step; below it a second of flight is over a million steps
MAX_TIMESTEP = 0.1  # s


def max_rotors() -> int:
    """The rotor limit in force: ``MJROTOR_MAX_ROTORS`` if set, else :data:`MAX_ROTORS`."""
    return env_limit("MJROTOR_MAX_ROTORS", MAX_ROTORS)
