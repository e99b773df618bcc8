"""Events of a flight in a world: what happened, when, to which bodies.

An :class:`Event` is what ``--json`` lists under ``events``: at least ``time_s``, ``kind``,
``bodies`` and ``speed_m_s``. A collision names the vehicle's body first, then the body it hit
(a scene body, another vehicle's body, or for a geom written straight into ``<worldbody>`` that
geom's name); ``speed_m_s`` is the speed at which they approached along the contact normal, in the
step before they touched.
"""

from __future__ import annotations

from dataclasses import dataclass, field

COLLISION = "collision"


@dataclass(frozen=True)
class Event:
    time_s: float  # simulated time of the first sample at which it holds
    kind: str  # "collision", ...
    bodies: tuple[str, ...] = ()  # the vehicle's body first
    speed_m_s: float = 0.0  # impact speed along the contact normal
    vehicle: int | None = None  # index of the vehicle in the world
    detail: dict = field(default_factory=dict)  # geoms, contact point, normal, relative speed ...

    def as_dict(self) -> dict:
        out = {"time_s": self.time_s, "kind": self.kind, "bodies": list(self.bodies), "speed_m_s": self.speed_m_s}
        if self.vehicle is not None:
            out["vehicle"] = self.vehicle
        out.update(self.detail)
        return out

    def text(self) -> str:
        """One line for a log: ``collision: h6/vehicle hit wall_east at 2 m/s``."""
        if self.kind == COLLISION and len(self.bodies) == 2:
            return f"collision: {self.bodies[0]} hit {self.bodies[1]} at {self.speed_m_s:.3g} m/s"
        return f"{self.kind}: {', '.join(self.bodies)}"
