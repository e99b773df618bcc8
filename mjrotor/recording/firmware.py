"""A flight with a firmware in the loop, in the recording: the RC channels the pilot's script sent,
the motor outputs the firmware answered, and the firmware's events.

From ``trajectory.streams`` (:meth:`mjrotor.firmware.bridge.FirmwareInTheLoop.streams`): ``rc.channels``
(roll, pitch, throttle, yaw, arm, mode: the neutral values, sticks in [-1, 1], throttle in [0, 1],
arm 0/1, mode 0 acro, 1 horizon, 2 angle) and ``motors.output`` (each rotor's output in [0, 1], rotor
order) at ``rc.time``; the events from ``trajectory.meta["firmware"]["events"]``.
"""

from __future__ import annotations

import numpy as np

from ..types.trajectory import Trajectory
from .events import Event
from .framing import plot_layout
from .series import FLOWN_WIDTH, Plot, Series, rotor_colors

FIRMWARE = "timeseries/firmware"
STICK_COLORS = ((230, 60, 60), (40, 160, 60), (60, 110, 230), (200, 140, 0))  # roll pitch throttle yaw


def firmware_plots(traj: Trajectory) -> list[Plot]:
    """The RC sticks, the switches and the motor outputs (none for a flight without a firmware)."""
    s = traj.streams
    if "rc.time" not in s or len(s["rc.time"]) == 0:
        return []
    t = s["rc.time"]
    rc = np.asarray(s["rc.channels"], dtype=float).reshape(len(t), -1)
    u = np.asarray(s["motors.output"], dtype=float).reshape(len(t), -1)
    plots = []
    sticks = Series(f"{FIRMWARE}/rc/sticks", rc[:, :4], ["roll [-1, 1]", "pitch [-1, 1]", "throttle [0, 1]",
                                                          "yaw [-1, 1]"], list(STICK_COLORS), [FLOWN_WIDTH] * 4, time=t)
    plot = Plot(f"{FIRMWARE}/rc/sticks", "RC: sticks (the script)", [sticks])
    plot.layout = plot_layout(t, rc[:, :4], 4, y_range=(-1.05, 1.05), make_room=True)
    plots.append(plot)
    switches = Series(f"{FIRMWARE}/rc/switches", rc[:, 4:6], ["arm (0 off, 1 on)", "mode (0 acro, 1 horizon, 2 angle)"],
                      [(150, 60, 200), (0, 150, 150)], [FLOWN_WIDTH] * 2, time=t)
    plot = Plot(f"{FIRMWARE}/rc/switches", "RC: switches (the script)", [switches])
    plot.layout = plot_layout(t, rc[:, 4:6], 2, y_range=(-0.1, 2.1), make_room=True)
    plots.append(plot)
    n = u.shape[1]
    motors = Series(f"{FIRMWARE}/motors", u, [f"rotor {i + 1} [0, 1]" for i in range(n)], rotor_colors(n),
                    [FLOWN_WIDTH] * n, time=t)
    plot = Plot(f"{FIRMWARE}/motors", "firmware: motor outputs (rotor order)", [motors])
    plot.layout = plot_layout(t, u, n, y_range=(-0.02, 1.02), make_room=True)
    plots.append(plot)
    return plots


def firmware_events(traj: Trajectory) -> list[Event]:
    """The firmware's and the RC script's events: armed, disarmed, mode and arm switch changes."""
    fw = traj.meta.get("firmware")
    if not isinstance(fw, dict):
        return []
    out = []
    for e in fw.get("events", []):
        kind, detail = e.get("kind", ""), e.get("detail", "")
        text = {"armed": "firmware: armed (motors spinning)", "disarmed": "firmware: disarmed (motors stopped)",
                "mode": f"RC: flight mode switch to {detail}", "arm_switch": f"RC: arm switch {detail}"}.get(
            kind, f"{kind}: {detail}")
        out.append(Event(float(e["time_s"]), text, "WARN" if kind == "disarmed" else "INFO"))
    return out
