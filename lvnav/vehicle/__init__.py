"""The truth's vehicle: the 6-DOF plant and this run's vehicle errors.

The design tables the plant flies (propulsion, mass properties, aerodynamics, timeline) are
shared with the onboard software's nominal model and live in :mod:`lvnav.models.vehicle`.
"""
