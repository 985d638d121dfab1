"""Assembly of (epoch, satellite) -> value samples into dense arrays, shared by the readers."""

import numpy as np


def dense_table(samples, width):
    """Arrange samples into arrays indexed by epoch and satellite.

    Args:
        samples: list of ((week, seconds), prn, values) with ``values`` a sequence of
            ``width`` floats.
        width: number of values per sample.

    Returns:
        (gps_week (n_epochs,) int, gps_seconds (n_epochs,) float, prn (n_sat,) int,
        values (n_epochs, n_sat, width) float, NaN where a satellite has no sample), epochs
        and PRNs sorted ascending. A repeated (epoch, satellite) keeps the last sample.
    """
    epochs = sorted({epoch for epoch, _, _ in samples})
    prns = sorted({prn for _, prn, _ in samples})
    epoch_index = {epoch: k for k, epoch in enumerate(epochs)}
    prn_index = {prn: k for k, prn in enumerate(prns)}
    table = np.full((len(epochs), len(prns), width), np.nan)
    for epoch, prn, values in samples:
        table[epoch_index[epoch], prn_index[prn]] = values
    gps_week = np.array([week for week, _ in epochs], dtype=np.int64)
    gps_seconds = np.array([seconds for _, seconds in epochs], dtype=float)
    return gps_week, gps_seconds, np.array(prns, dtype=np.int64), table
