"""Firmware in the loop: a real flight controller's firmware flies mjrotor's airframes.

    mjrotor sitl betaflight x4 --rc angle_hover     # Betaflight 4.6's SITL, lock step (docs/firmware.md)

The layers: a firmware is a :class:`~.link.FirmwareLink` (frames in, motor outputs out: Betaflight's
SITL in :mod:`.betaflight`); :mod:`.bridge` flies it on mjrotor's engine and sensor models once per
firmware loop; :mod:`.rc` holds the pilot's RC scripts; :mod:`.flight` makes the whole a scenario
that every part of mjrotor (ground contact, scenes, wind, recording) flies as its own.
"""
