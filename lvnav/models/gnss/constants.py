"""GPS constants, named as IS-GPS-200 names them (20.3.3.4.3, Table 20-IV; 20.3.3.3.3.1).

The broadcast and almanac orbit algorithms are defined with these exact values; using others
(for example the EGM96 or IERS value of the gravitational parameter) shifts the computed
satellite positions by metres.
"""

MU = 3.986005e14
"""mu [m^3/s^2]: WGS 84 value of the Earth's gravitational constant for GPS users."""

OMEGA_DOT_E = 7.2921151467e-5
"""Omega-dot_e [rad/s]: WGS 84 value of the Earth's rotation rate."""

C = 2.99792458e8
"""c [m/s]: speed of light."""

F = -4.442807633e-10
"""F [s/m^(1/2)]: relativistic clock correction constant, F = -2 sqrt(mu) / c^2."""

PI = 3.1415926535898
"""pi [-]: the value IS-GPS-200 uses to convert semicircles to radians."""

SECONDS_PER_WEEK = 604800.0
"""[s] in one GPS week."""

SECONDS_PER_DAY = 86400.0
"""[s] in one day."""
