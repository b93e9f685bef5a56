"""Physical constants used everywhere in shipsim [SI units]."""

#: Gravitational acceleration [m/s^2]
G = 9.80665
#: Speed of light in vacuum [m/s]
C0 = 299_792_458.0
#: Vacuum permittivity [F/m] (CODATA 2018)
EPS0 = 8.8541878128e-12
#: Boltzmann constant [J/K]
K_BOLTZMANN = 1.380649e-23
#: Sea-water density [kg/m^3]
RHO_SEAWATER = 1025.0
#: One knot [m/s]
KNOT = 1852.0 / 3600.0
