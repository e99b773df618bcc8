"""Physical constants used everywhere (one place)."""

GRAVITY = 9.81  # m/s^2, standard MuJoCo value; written explicitly into every MJCF
AIR_DENSITY = 1.225  # kg/m^3, ISA sea level
E3 = (0.0, 0.0, 1.0)
