"""The vehicle's design tables: propulsion, mass properties, aerodynamics, staging timeline.

Plain functions and small immutable objects built from the scenario's vehicle data. The truth
plant flies them with this run's errors; guidance and the autopilot build their nominal model
of the vehicle from the same tables without them (:mod:`lvnav.control.vehicle_model`).
"""
