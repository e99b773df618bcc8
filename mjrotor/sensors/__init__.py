"""Sensor models: MuJoCo's own sensors on the vehicle's sites, and mjrotor's noise on top.

:class:`SensorSuite` samples one vehicle's sensors from a flight (an engine observer), each at its
own rate with its latency; :mod:`.noise` holds the noise processes, :mod:`.measurement` one measurement
model per sensor kind. See docs/sensors.md.
"""

from .noise import InertialErrors, allan_deviation
from .suite import Sample, SensorObserver, SensorProbe, SensorSuite

__all__ = ["InertialErrors", "Sample", "SensorObserver", "SensorProbe", "SensorSuite", "allan_deviation"]
