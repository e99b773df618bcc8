"""Airframe sections ``sensors`` (IMU, magnetometer, barometer, GPS, motion capture, rangefinder)
and ``camera`` (an onboard colour and depth camera).

Each sensor has a mounting pose in the body frame (``position``, m, and ``orientation``, roll,
pitch, yaw in degrees, R = Rz(yaw) Ry(pitch) Rx(roll) from the sensor frame to the body frame), a
``rate`` (Hz; its period must be a whole number of physics steps) and a ``latency`` (s: a sample
of the truth at t is stamped t + latency). The defaults are typical MEMS figures; each field's
description names its source:

* IMU: TDK InvenSense ICM-42688-P datasheet (DS-000347 rev 1.x): gyro noise 0.0028 deg/s/sqrt(Hz),
  initial zero-rate offset +-0.5 deg/s, sensitivity tolerance +-0.5 %, cross-axis +-1.25 %, range
  +-2000 deg/s at 16 bits; accelerometer noise 70 ug/sqrt(Hz), zero-g offset +-20 mg, sensitivity
  tolerance +-0.5 %, cross-axis +-1 %, range +-16 g at 16 bits. The datasheet gives no bias random
  walk: that default is PX4's Gazebo IMU plugin's (gyro 3.8785e-5 rad/s^2/sqrt(Hz), accel 6e-3
  m/s^3/sqrt(Hz)).
* Magnetometer: Bosch BMM150 (rms noise ~0.3 uT, resolution 0.3 uT, range +-1300 uT).
* Barometer: Bosch BMP388 (relative accuracy +-0.08 hPa ~ +-0.66 m; the in-flight noise from the
  rotors' wash dominates the datasheet's few-centimetre noise, hence 0.1 m).
* GPS: a u-blox M9N-class receiver (10 Hz, velocity 0.05 m/s); the position error is a
  first-order Gauss-Markov process (the receiver's short-term, correlated error).
* Motion capture: a Vicon/OptiTrack-class system (sub-millimetre, 0.1 deg, 200 Hz, 5 ms).
* Rangefinder: ST VL53L1X time-of-flight (up to 4 m, 50 Hz, a few millimetres of noise).

MuJoCo's ``noise`` attribute is metadata only: mjrotor adds the noise (mjrotor.sensors).
"""

from __future__ import annotations

import math
from typing import Annotated, Any, ClassVar

from pydantic import Field, model_validator

from ...util.suggest import suggest
from ...util.validation import Flag, Int, Num, SpecModel, Vec, bad
from ...util.yamlio import excerpt

DEG = math.pi / 180.0
G = 9.80665
MAX_RATE = 1e5  # Hz
MAX_LATENCY = 10.0  # s

Rate = Annotated[float, Num(positive=True, unit="Hz", maximum=MAX_RATE)]
Latency = Annotated[float, Num(nonnegative=True, unit="s", maximum=MAX_LATENCY)]
Position = Annotated[tuple[float, float, float], Vec(3, unit="m, body frame FLU, relative to the COG")]
Orientation = Annotated[tuple[float, float, float], Vec(3, unit="deg, roll pitch yaw of the sensor frame in the body")]


def spread(unit: str, maximum: float = 1e6) -> Num:
    return Num(nonnegative=True, unit=unit, maximum=maximum)


class Mounted(SpecModel):
    """Fields every sensor has: where it sits, how often it samples, how late a sample arrives."""

    position: Position = Field((0.0, 0.0, 0.0), description="Mounting position, body frame FLU, m.")
    orientation: Orientation = Field(
        (0.0, 0.0, 0.0), description="Mounting orientation: roll, pitch, yaw of the sensor frame in the body, deg."
    )
    rate: Rate = Field(100.0, description="Sample rate, Hz (a whole number of physics steps per sample).")
    latency: Latency = Field(0.0, description="A sample of the truth at t is stamped t + latency, s.")


class InertialAxis(SpecModel):
    """Error model of one three-axis inertial sensor (the accelerometer or the gyro):
    y = Q(sat((I + S + M) x + b0 + b_rw(t) + n)), S = diag(scale errors), M the misalignment
    (off-diagonal), b0 a constant bias drawn at turn-on, b_rw a random walk, n white noise."""

    what: ClassVar[str] = "a mapping with noise_density, bias_random_walk, bias_turn_on, ..."

    noise_density: Annotated[float, spread("m/s^2 or rad/s per sqrt(Hz)")] = Field(description="White noise density.")
    bias_random_walk: Annotated[float, spread("m/s^3 or rad/s^2 per sqrt(Hz)")] = Field(description="Bias random walk.")
    bias_turn_on: Annotated[float, spread("m/s^2 or rad/s, 1 sigma")] = Field(
        description="Turn-on bias spread (1 sigma)."
    )
    scale_factor: Annotated[float, spread("fraction, 1 sigma", 1.0)] = Field(
        0.005, description="Scale-factor error per axis, 1 sigma (ICM-42688-P: +-0.5 %)."
    )
    misalignment: Annotated[float, spread("rad, 1 sigma", 1.0)] = Field(
        0.01, description="Cross-axis (misalignment) terms, 1 sigma, rad (ICM-42688-P: +-1 to 1.25 %)."
    )
    range: Annotated[float, Num(positive=True, unit="m/s^2 or rad/s, full scale")] = Field(
        description="Saturation, +-range."
    )
    resolution: Annotated[float, spread("m/s^2 or rad/s per LSB")] = Field(description="Quantisation step (0: none).")


def _accel() -> InertialAxis:
    return InertialAxis(
        noise_density=70e-6 * G, bias_random_walk=6.0e-3, bias_turn_on=0.020 * G, scale_factor=0.005,
        misalignment=0.01, range=16 * G, resolution=16 * G / 32768,
    )


def _gyro() -> InertialAxis:
    return InertialAxis(
        noise_density=0.0028 * DEG, bias_random_walk=3.8785e-5, bias_turn_on=0.5 * DEG, scale_factor=0.005,
        misalignment=0.0125, range=2000 * DEG, resolution=2000 * DEG / 32768,
    )


class ImuSection(Mounted):
    """An IMU: MuJoCo's accelerometer (specific force, m/s^2) and gyro (rad/s) on one site.
    Defaults: TDK ICM-42688-P (see the module's docstring)."""

    what: ClassVar[str] = "an imu mapping (rate, latency, position, orientation, accelerometer, gyroscope)"

    rate: Rate = Field(500.0, description="Sample rate, Hz.")
    accelerometer: InertialAxis = Field(
        default_factory=_accel,
        description="Accelerometer, m/s^2: noise 70 ug/sqrt(Hz), turn-on 20 mg, +-16 g at 16 bits (ICM-42688-P); "
        "bias random walk 6e-3 m/s^3/sqrt(Hz) (PX4 Gazebo IMU plugin).",
    )
    gyroscope: InertialAxis = Field(
        default_factory=_gyro,
        description="Gyro, rad/s: noise 0.0028 deg/s/sqrt(Hz), turn-on 0.5 deg/s, +-2000 deg/s at 16 bits "
        "(ICM-42688-P); bias random walk 3.8785e-5 rad/s^2/sqrt(Hz) (PX4 Gazebo IMU plugin).",
    )


class MagnetometerSection(Mounted):
    """MuJoCo's magnetometer (the world field in the sensor frame, T), then hard and soft iron:
    y = S_soft (R^T B_world) + b_hard + n. Defaults: Bosch BMM150."""

    what: ClassVar[str] = "a magnetometer mapping (rate, field, noise, hard_iron, soft_iron)"

    rate: Rate = Field(50.0, description="Sample rate, Hz.")
    field: Annotated[tuple[float, float, float], Vec(3, unit="T, world frame (x north, z up)")] = Field(
        (2.1e-5, 0.0, -4.3e-5), description="The Earth's field, world frame, T (default: central Europe)."
    )
    noise: Annotated[float, spread("T, 1 sigma per axis")] = Field(3e-7, description="White noise, T (BMM150 0.3 uT).")
    hard_iron: Annotated[tuple[float, float, float], Vec(3, unit="T, sensor frame")] = Field(
        (0.0, 0.0, 0.0), description="Hard-iron offset, sensor frame, T."
    )
    soft_iron: Annotated[tuple[float, ...], Vec(9, unit="3x3 matrix, row by row")] = Field(
        (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0), description="Soft-iron matrix, row by row (identity: none)."
    )
    resolution: Annotated[float, spread("T per LSB")] = Field(3e-7, description="Quantisation step, T (BMM150).")


class BarometerSection(Mounted):
    """Barometric altitude (the site's height, m) with a turn-on offset, a drift (random walk) and
    white noise. Defaults: Bosch BMP388."""

    what: ClassVar[str] = "a barometer mapping (rate, noise, drift, bias_turn_on)"

    rate: Rate = Field(50.0, description="Sample rate, Hz.")
    noise: Annotated[float, spread("m, 1 sigma")] = Field(0.1, description="White noise on the altitude, m.")
    drift: Annotated[float, spread("m/sqrt(s)")] = Field(
        0.01, description="Random-walk drift of the altitude, m/sqrt(s)."
    )
    bias_turn_on: Annotated[float, spread("m, 1 sigma")] = Field(
        0.0, description="Turn-on offset, m, 1 sigma (BMP388 relative accuracy +-0.66 m; 0: referenced at take-off)."
    )


class GpsSection(Mounted):
    """GPS position (the antenna's, m) and velocity (m/s), world frame, at 5-10 Hz: position
    error a first-order Gauss-Markov process (sigma, correlation time) plus white noise,
    velocity white noise. Defaults: a u-blox M9N-class receiver."""

    what: ClassVar[str] = "a gps mapping (rate, latency, position_sigma, correlation_time, velocity_noise)"

    rate: Rate = Field(10.0, description="Sample rate, Hz (5-10 Hz for a GPS).")
    latency: Latency = Field(0.1, description="Stamped this long after the truth it measures, s.")
    position_sigma: Annotated[tuple[float, float, float], Vec(3, unit="m, 1 sigma, x y z", nonnegative=True)] = Field(
        (0.5, 0.5, 1.0), description="Steady-state sigma of the correlated position error, m (x, y, z)."
    )
    correlation_time: Annotated[float, Num(positive=True, unit="s", maximum=1e6)] = Field(
        60.0, description="Correlation time of the position error, s."
    )
    position_noise: Annotated[float, spread("m, 1 sigma")] = Field(0.05, description="White position noise, m.")
    velocity_noise: Annotated[float, spread("m/s, 1 sigma")] = Field(
        0.05, description="White velocity noise, m/s (u-blox: 0.05 m/s)."
    )


class MocapSection(Mounted):
    """Motion-capture pose: position (m) and attitude of the marker frame, world frame.
    Defaults: a Vicon/OptiTrack-class system."""

    what: ClassVar[str] = "a mocap mapping (rate, latency, position_noise, attitude_noise)"

    rate: Rate = Field(200.0, description="Sample rate, Hz.")
    latency: Latency = Field(0.005, description="Stamped this long after the truth it measures, s.")
    position_noise: Annotated[float, spread("m, 1 sigma")] = Field(5e-4, description="Position noise, m.")
    attitude_noise: Annotated[float, spread("deg, 1 sigma", 180.0)] = Field(0.1, description="Attitude noise, deg.")


class RangefinderSection(Mounted):
    """MuJoCo's rangefinder: the distance along the sensor frame's +z axis to the first geom
    (-1 when nothing is within range). Defaults: ST VL53L1X, pointing down."""

    what: ClassVar[str] = "a rangefinder mapping (rate, orientation, noise, min_range, max_range)"

    orientation: Orientation = Field(
        (180.0, 0.0, 0.0), description="Roll, pitch, yaw of the sensor frame; the beam is its +z (default: down), deg."
    )
    rate: Rate = Field(50.0, description="Sample rate, Hz.")
    noise: Annotated[float, spread("m, 1 sigma")] = Field(0.005, description="White noise on the distance, m.")
    min_range: Annotated[float, Num(nonnegative=True, unit="m", maximum=1e4)] = Field(0.04, description="m.")
    max_range: Annotated[float, Num(positive=True, unit="m", maximum=1e4)] = Field(4.0, description="m.")

    @model_validator(mode="after")
    def _ranges(self) -> RangefinderSection:
        if self.min_range >= self.max_range:
            why = f"expected a max_range above min_range ({self.min_range:g} m), got {self.max_range:g}"
            raise bad(why, "max_range")
        return self


class SensorsSection(SpecModel):
    """The sensors on board: give a sensor's key to fit it (``imu: {}`` takes every default)."""

    what: ClassVar[str] = "a mapping of sensors (imu, magnetometer, barometer, gps, mocap, rangefinder, noise, seed)"

    noise: Annotated[bool, Flag()] = Field(True, description="Add the noise models (false: exact readings).")
    seed: Annotated[int, Int("a whole number >= 0", minimum=0, maximum=2**63 - 1)] = Field(
        0, description="Added to the run's seed (each vehicle of a batch draws its own stream)."
    )
    imu: ImuSection | None = Field(None, description="Accelerometer and gyro (ICM-42688-P defaults).")
    magnetometer: MagnetometerSection | None = Field(None, description="Magnetometer (BMM150 defaults).")
    barometer: BarometerSection | None = Field(None, description="Barometric altitude (BMP388 defaults).")
    gps: GpsSection | None = Field(None, description="GPS position and velocity (u-blox M9N-class defaults).")
    mocap: MocapSection | None = Field(None, description="Motion-capture pose (Vicon/OptiTrack-class defaults).")
    rangefinder: RangefinderSection | None = Field(None, description="Rangefinder (VL53L1X defaults, down).")

    @model_validator(mode="before")
    @classmethod
    def _known_kinds(cls, value: Any) -> Any:
        if isinstance(value, dict):
            for key in value:
                if isinstance(key, str) and key not in cls.model_fields:
                    raise bad(
                        f"unknown sensor kind {excerpt(key)!r}{suggest(key, list(SENSOR_KINDS))}; "
                        f"expected one of {', '.join(SENSOR_KINDS)} (or noise, seed)",
                        key,
                    )
        return value

    def kinds(self) -> tuple[str, ...]:
        """The sensors fitted, in a fixed order."""
        return tuple(k for k in SENSOR_KINDS if getattr(self, k) is not None)


SENSOR_KINDS = ("imu", "magnetometer", "barometer", "gps", "mocap", "rangefinder")
# pixels per side: beyond any OpenGL's renderbuffer (Mesa's here: 16384); what the renderer can really
# allocate is found when the camera is made (mjrotor.sensors.camera: an InputError naming the back-end)
MAX_PIXELS = 32768
Pixels = Annotated[int, Int(f"a whole number of pixels in [1, {MAX_PIXELS}]", minimum=1, maximum=MAX_PIXELS)]


class CameraSection(Mounted):
    """An onboard camera: colour and depth frames rendered offscreen by mujoco.Renderer. The
    orientation turns a camera that looks forward (optical axis body +x, image up body +z)."""

    what: ClassVar[str] = "a camera mapping (width, height, fovy, rate, position, orientation)"

    rate: Rate = Field(10.0, description="Frames per second.")
    width: Pixels = Field(
        160, description="Image width, pixels."
    )
    height: Pixels = Field(
        120, description="Image height, pixels."
    )
    fovy: Annotated[float, Num(positive=True, unit="deg, vertical field of view", maximum=179.0)] = Field(
        60.0, description="Vertical field of view, deg."
    )
    depth: Annotated[bool, Flag()] = Field(True, description="Render a depth frame beside the colour frame.")
    shadows: Annotated[bool, Flag()] = Field(
        False, description="Render shadows (costly with software OpenGL: see docs/sensors.md for the cost per frame)."
    )
