"""Plain models that the truth and the onboard software both use (numpy and scipy, no Drake).

What a real receiver, flight computer or design office carries as published algorithms and
data, and what lvnav's truth models build on, written once:

- ``gnss``: the IS-GPS-200 user algorithms (GPS time, broadcast ephemeris and Kepler orbit,
  almanacs), the RINEX and SP3 readers, the nominal constellation, the broadcast ionosphere
  and troposphere models, the local ENU axes and the DOPs;
- ``processes``: the first-order Gauss-Markov process and the receiver clock's two-state
  process, their exact discretization and their sampling;
- ``grades``: the inertial sensors' data-sheet grades (the truth draws a run's errors from
  them, the filter takes its assumptions from them);
- ``standard_atmosphere``: the U.S. Standard Atmosphere 1976 and its fast look-up table;
- ``vehicle``: the vehicle's design tables (propulsion, mass properties, aerodynamics,
  staging timeline).

The truth-only parts of the world (this run's dispersions and winds, the plant, the sensors'
error draws) and the onboard algorithms live elsewhere; both sides import this package, and it
imports neither of them.
"""
