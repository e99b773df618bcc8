"""Flight logs: read (the neutral CSV, PX4 ULog), written (``mjrotor run --log``), replayed against
a model (``mjrotor replay``) and used to identify a vehicle (``mjrotor identify``). docs/real-flights.md.

The log itself is :class:`mjrotor.types.telemetry.FlightLog` (it travels between layers); this
package reads and writes it (:mod:`.csvread`, :mod:`.ulogread`, :mod:`.csvwrite`,
:mod:`.fromflight`), predicts what a model says of it (:mod:`.predict`, :mod:`.rollouts`), compares
(:mod:`.replay`) and fits (:mod:`.identify`).
"""

from .reading import read_log

__all__ = ["read_log"]
