"""Betaflight SITL's UDP packets and the frames they are in (``src/platform/SIMULATOR/target/SITL/target.h``).

Little-endian, as the firmware's C structs lay them out (sizes checked with gcc's ``offsetof``):

* ``fdm_packet`` -> UDP 9003, 144 B, 18 doubles: timestamp (s), gyro (3, rad/s), accelerometer (3,
  m/s^2), attitude quaternion (w, x, y, z), velocity (3, m/s), position (3, m), pressure (Pa);
* ``rc_packet`` -> UDP 9004, 40 B: timestamp (double, s), 16 channels (uint16, us), AETR order:
  0 roll, 1 pitch, 2 throttle, 3 yaw, 4 AUX1, 5 AUX2, ...; in lock step (mjrotor's patch) it rides
  in the same datagram right after the state packet (184 B to 9003): it then takes effect exactly
  with that loop, and the firmware is woken once per loop;
* ``servo_packet_raw`` <- UDP 9001, 68 B: motor count (uint16), 2 bytes of padding, 16 floats:
  each motor's output in us (1000 = stopped, 2000 = full), then the servos.

Frames. mjrotor's world is Z up and its body FLU (x forward, y left, z up); Betaflight's flight code
works in the body's FRD axes with the earth NED (x north = mjrotor's x, y east = mjrotor's -y, z down).
What the SITL target does with each field, measured on the binary: the gyro's y and z are negated
(``(p, q, r)`` in -> ``(p, -q, -r)`` in the firmware), so the packet carries the FLU body rates and
the firmware reads them as FRD ones; the accelerometer's three axes are negated and scaled by 256/g,
so the packet carries minus the specific force in FLU (at rest, level: (0, 0, -9.80665) -> 256 on the
firmware's z); the quaternion (body FRD -> earth NED, w first) is the attitude itself (this target has
no attitude estimator of its own); velocity and position feed only a virtual GPS this build does not
use; the pressure feeds the virtual barometer.
"""

from __future__ import annotations

import struct

import numpy as np

FDM = struct.Struct("<18d")
RC = struct.Struct("<d16H")
MOTORS_RAW = struct.Struct("<H2x16f")
FDM_SIZE, RC_SIZE, MOTORS_RAW_SIZE = FDM.size, RC.size, MOTORS_RAW.size  # 144, 40, 68
STATE_RC_SIZE = FDM_SIZE + RC_SIZE  # a lock-step loop's one datagram
PORT_MOTORS_RAW, PORT_MOTORS, PORT_STATE, PORT_RC, PORT_CLI = 9001, 9002, 9003, 9004, 5761
RC_CHANNELS = 16
PWM_STOP_US, PWM_FULL_US = 1000.0, 2000.0


def quaternion_frd_ned(q_flu: np.ndarray) -> tuple[float, float, float, float]:
    """mjrotor's attitude (w, x, y, z: body FLU -> world Z up) as body FRD -> earth NED (x north =
    the world's x): the rotation by pi about x on both sides, which negates y and z."""
    return (float(q_flu[0]), float(q_flu[1]), -float(q_flu[2]), -float(q_flu[3]))


def pack_fdm(buf: bytearray | memoryview, t: float, gyro_flu: np.ndarray, specific_force_flu: np.ndarray,
             q_flu: np.ndarray, velocity_world: np.ndarray, position_world: np.ndarray, pressure: float) -> None:
    """Write the state packet of one tick into ``buf`` (144 B), in the frames the target expects
    (module docstring): the gyro as measured (FLU), minus the specific force (FLU), the attitude
    FRD -> NED, velocity and position NED."""
    w, x, y, z = quaternion_frd_ned(q_flu)
    FDM.pack_into(
        buf, 0, t,
        float(gyro_flu[0]), -float(gyro_flu[1]), -float(gyro_flu[2]),
        -float(specific_force_flu[0]), -float(specific_force_flu[1]), -float(specific_force_flu[2]),
        w, x, y, z,
        float(velocity_world[0]), -float(velocity_world[1]), -float(velocity_world[2]),
        float(position_world[0]), -float(position_world[1]), -float(position_world[2]),
        pressure,
    )


def pack_rc(buf: bytearray, t: float, channels_us: list[int], offset: int = 0) -> None:
    """Write the RC packet (timestamp, 16 channels in us) into ``buf`` (40 B from ``offset``)."""
    RC.pack_into(buf, offset, t, *channels_us)


def unpack_motors(data: bytes) -> tuple[int, tuple[float, ...]]:
    """(motor count, the 16 raw outputs in us) of a ``servo_packet_raw``."""
    count, *values = MOTORS_RAW.unpack_from(data)
    return int(count), tuple(values)


def motor_outputs(reply: bytes | bytearray | memoryview, size: int, n_motors: int, rotor_of_motor: np.ndarray,
                  out: np.ndarray) -> str | None:
    """The normalised rotor commands (0-1, in mjrotor's rotor order: ``out[rotor_of_motor[m]]`` is
    motor m's) of the ``size`` bytes received in ``reply``; what is wrong with the packet instead
    (None: nothing): its size, a motor count that is not the airframe's, an output that is not a
    finite number (a NaN would pass the clip to 0-1 and reach the physics)."""
    if size != MOTORS_RAW_SIZE:
        return f"a {size}-byte motor packet on UDP {PORT_MOTORS_RAW}, expected {MOTORS_RAW_SIZE}"
    count = struct.unpack_from("<H", reply)[0]
    if count != n_motors:
        return f"{count} motors driven, where the airframe has {n_motors} rotors"
    raw = np.frombuffer(reply, dtype="<f4", count=count, offset=4)
    if not np.isfinite(raw).all():
        m = int(np.flatnonzero(~np.isfinite(raw))[0])
        return f"motor {m + 1}'s output {float(raw[m])} us, not a number of microseconds"
    out[rotor_of_motor] = raw
    out -= PWM_STOP_US
    out *= 1.0 / (PWM_FULL_US - PWM_STOP_US)
    np.clip(out, 0.0, 1.0, out=out)
    return None
