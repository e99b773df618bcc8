"""Propulsion: propeller database, thrust-stand fitting, coaxial interference, battery and power.

One module per job:

* :mod:`.database` - the propeller database (``assets/propellers.yaml``): C_T, C_P -> b, d;
* :mod:`.fitting` - thrust-stand fitting of b (eq. 13) and d (eq. 14) by least squares;
* :mod:`.standdata` - reading and validating thrust-stand CSV files;
* :mod:`.coax` - the lower rotor of a coaxial pair in the upper one's wake;
* :mod:`.powertrain` - motor and ESC efficiency, avionics power, electrical power;
* :mod:`.battery` - battery with internal resistance (voltage sag), Peukert, hover discharge;
* :mod:`.endurance` - a hover flight in the simulator while the battery discharges.

``propeller_coefficients(name) -> (b, d)`` is what :mod:`mjrotor.model.airframe` calls for
``propulsion: {propeller: NAME}``.
"""

from __future__ import annotations

from .database import (
    Propeller,
    PropellerDatabase,
    get_propeller,
    load_database,
    propeller_coefficients,
    propeller_names,
)

__all__ = [
    "Propeller",
    "PropellerDatabase",
    "get_propeller",
    "load_database",
    "propeller_coefficients",
    "propeller_names",
]
