"""GPS time as (week, seconds of week), and calendar dates in GPS time.

GPS time started at 1980-01-06 00:00:00 (the start of week 0) and has no leap seconds. Weeks
here are full (continuous) week numbers, never taken modulo 1024; the few readers that meet a
10-bit week (almanacs) say how they resolve it.
"""

import datetime

import numpy as np

from lvnav.models.gnss.constants import SECONDS_PER_DAY, SECONDS_PER_WEEK

GPS_EPOCH = datetime.date(1980, 1, 6)
"""Calendar date of the start of GPS week 0 (a Sunday)."""


def gps_week_seconds(year, month, day, hour=0, minute=0, second=0.0):
    """Full GPS week and seconds of week of a calendar date and time read in GPS time.

    Args:
        year, month, day: calendar date (four-digit year).
        hour, minute: integers.
        second: [s] float, may carry a fraction.

    Returns:
        (week, seconds): full GPS week (int) and seconds of that week [s] (float, in [0, 604800)
        when the inputs are a normal time of day).
    """
    days = (datetime.date(year, month, day) - GPS_EPOCH).days
    week, day_of_week = divmod(days, 7)
    seconds = day_of_week * SECONDS_PER_DAY + hour * 3600.0 + minute * 60.0 + second
    return int(week), float(seconds)


def seconds_between(week_a, seconds_a, week_b, seconds_b):
    """Time from instant b to instant a, (week_a - week_b) * 604800 + (seconds_a - seconds_b).

    Computed with the week difference first, so the result keeps the resolution of the seconds
    fields instead of that of a count of seconds since 1980. Broadcasts over numpy arrays.

    Returns:
        [s] float or array.
    """
    week_a = np.asarray(week_a)
    week_b = np.asarray(week_b)
    return (week_a - week_b) * SECONDS_PER_WEEK + (
        np.asarray(seconds_a, dtype=float) - np.asarray(seconds_b, dtype=float)
    )
