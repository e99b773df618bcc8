"""Named sensor sets for an airframe without a ``sensors:`` section (``mjrotor run --sensors NAME``).

* ``mocap``: IMU and motion capture (an indoor lab);
* ``gps``: IMU, GPS, barometer and magnetometer (outdoors, as a PX4 vehicle flies).

Every sensor takes its defaults (mjrotor.model.schema.sensors); :func:`with_camera` adds the
default onboard camera (``mjrotor run --camera``).
"""

from __future__ import annotations

from dataclasses import replace

from ..model.airframe import Airframe
from ..model.schema.sensors import CameraSection, SensorsSection
from ..util.errors import InputError
from ..util.suggest import suggest

PRESETS: dict[str, dict] = {
    "mocap": {"imu": {}, "mocap": {}},
    "gps": {"imu": {}, "gps": {}, "barometer": {}, "magnetometer": {}},
}


def with_sensors(airframe: Airframe, preset: str | None) -> Airframe:
    """The airframe with the preset's sensors (None: its own ``sensors:``, else ``mocap``)."""
    if preset is None:
        if airframe.sensors is not None:
            return airframe
        preset = "mocap"
    if preset not in PRESETS:
        raise InputError(f"unknown sensor set {preset!r}{suggest(preset, list(PRESETS))}; expected one of "
                         f"{', '.join(PRESETS)}")
    return replace(airframe, sensors=SensorsSection.model_validate(PRESETS[preset]))


def with_camera(airframe: Airframe) -> Airframe:
    """The airframe with an onboard camera of the defaults (``mjrotor run --camera``) unless it has one."""
    return airframe if airframe.camera is not None else replace(airframe, camera=CameraSection())
