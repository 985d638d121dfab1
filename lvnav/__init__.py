"""lvnav: functional simulation of a launch vehicle's integrated onboard navigation system.

Conventions (stated once, pinned by tests in ``tests/unit/test_frames.py``):

Frames, one capital letter each:
    I  ICS, Earth-centred inertial: Z to the pole, X to the vernal equinox of the launch epoch
       (precession and nutation neglected).
    E  EGCS, Earth-centred Earth-fixed (Greenwich): R_EI = R_z(S), S = S0 + omega_E (t - t0).
    L  INCS, launch inertial navigation frame: origin at the pad, frozen in inertial space at
       lift-off; X horizontal along the launch azimuth, Y up along the geodetic normal, Z
       completing a right-handed triad.
    N  local ENU or NED where a plot needs it (the name says which).
    B  stage body: X along the vehicle axis towards the nose.
    P  gimbaled platform (the paper's NCS1 / ONCS).
    S  IMU case / sensor axes.
    A  GPS antenna.

Monogram notation (Drake): ``p_IB_I`` is the position of B from I's origin expressed in I;
``v_IB_I`` its velocity in I; ``w_IB_B`` the angular velocity of B in I expressed in B.
``R_LB`` takes a vector expressed in B to L (``v_L = R_LB @ v_B``); adjacent letters cancel:
``R_IB = R_IL @ R_LB``. ``q_LB`` is the same rotation as a unit quaternion, scalar first,
Hamilton convention. The paper's elementary matrices R_x, R_y, R_z are coordinate (passive)
rotations: ``R_z(S)`` maps I coordinates to E coordinates, so ``R_EI = R_z(S)``.

Units are SI (m, s, kg, rad) throughout; degrees appear only at the scenario-file and plot
boundary, with ``_deg`` in the field name. Time ``t`` is seconds from lift-off.
"""

__version__ = "0.1.0"
