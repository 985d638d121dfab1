"""The truth's sensor models: the strapdown IMU, the gyro-stabilized platform, the GPS
constellation and receiver, and the receiver's scripted faults.

Each draws this run's errors and measures the truth; the onboard software sees only what they
put on their ports. The published algorithms they share with the onboard side (the GPS user
algorithms, the random processes, the data-sheet grades) are in :mod:`lvnav.models`.
"""
