"""Physical constants used everywhere (one place)."""

import math

GRAVITY = 9.81  # m/s^2, standard MuJoCo value; written explicitly into every MJCF
AIR_DENSITY = 1.225  # kg/m^3, ISA sea level
E3 = (0.0, 0.0, 1.0)
RPM_PER_RAD_S = 60.0 / (2.0 * math.pi)  # rpm in one rad/s (rpm is for people; the code uses rad/s)
# a command below 0 switches an mjrotor motor off (no torque; the rotor free-wheels): the lower end of its ctrlrange
MOTOR_OFF = -1.0
