"""The receiver fix's error in time: the autocorrelation the loose schemes' fix-error states model.

    python benchmarks/fix_error_correlation.py --seeds 101-130

Flies the ascent (lift-off to 350 s) of the reference scenario with ``integration: none`` for
each seed (the receiver's own filter alone), normalizes the fix's position error by its own
1-sigma per axis of L, and averages the products at each lag over the seeds and the epochs. A
fix error made of a white part (share w) and a first-order Gauss-Markov part (share 1 - w,
correlation time tau) has the normalized autocorrelation rho(0) = 1 and rho(k) = (1 - w)
exp(-k dt / tau) for k > 0; the fit of that form over the lags 1 s to ``--fit-max-lag`` gives
w and tau, printed per axis and pooled over the axes. The seeds are not those of the
acceptance campaigns (1-50), so the loose schemes' settings do not learn from the runs they
are judged on. Reads and prints only.
"""

import argparse
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from lvnav import messages as msg  # noqa: E402
from lvnav import simulation  # noqa: E402
from lvnav.scenario import load_scenario  # noqa: E402

NE = msg.NAVIGATION_ERROR


def _seeds(text: str) -> list[int]:
    first, _, last = text.partition("-")
    return list(range(int(first), int(last or first) + 1))


def normalized_fix_errors(scenario_path: Path, seed: int, sets: list[str]) -> np.ndarray:
    """The fix's position error over its 1-sigma, per L axis, at each epoch from lift-off
    (rows: epochs at the receiver's rate)."""
    scenario = load_scenario(scenario_path, ["integration=none", "simulation.end_time_s=350",
                                             "simulation.extend_past_injection=false", *sets],
                             seed=seed)
    ge = simulation.run(scenario).gps_error
    fields = dict(NE.slices)
    t = ge[:, NE.index("t")]
    dp = ge[:, fields["dp_L"]]
    sigma = ge[:, fields["sigma_p_L"]]
    ok = (t >= 0.0) & np.all(np.isfinite(sigma), axis=1) & np.all(sigma > 0.0, axis=1)
    return dp[ok] / sigma[ok]


def autocorrelation(runs: list[np.ndarray], max_lag: int) -> np.ndarray:
    """rho(k) per axis, k = 0..max_lag epochs: the mean over runs and epochs of z(t) z(t + k),
    over that of z(t)^2."""
    rho = np.zeros((max_lag + 1, 3))
    for k in range(max_lag + 1):
        rho[k] = np.mean([np.mean(z[:len(z) - k] * z[k:], axis=0) for z in runs
                          if len(z) > k], axis=0)
    return rho / rho[0]


def fit_white_and_markov(rho: np.ndarray, dt_s: float, max_lag: int) -> tuple[float, float]:
    """(w, tau) of rho(k) = (1 - w) exp(-k dt / tau), k = 1..max_lag: a straight line through
    log rho (rho > 0 only)."""
    k = np.arange(1, max_lag + 1)
    r = rho[1:max_lag + 1]
    use = r > 0.0
    slope, intercept = np.polyfit(k[use] * dt_s, np.log(r[use]), 1)
    return 1.0 - float(np.exp(intercept)), -1.0 / float(slope)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default=str(REPO / "scenarios" / "vv01_lares.yaml"))
    parser.add_argument("--seeds", default="101-130", help="first-last (inclusive)")
    parser.add_argument("--fit-max-lag", type=int, default=200, help="epochs (1 s each)")
    parser.add_argument("--set", action="append", default=[], help="scenario override")
    args = parser.parse_args(argv)
    runs = [normalized_fix_errors(Path(args.scenario), s, args.set) for s in _seeds(args.seeds)]
    rho = autocorrelation(runs, args.fit_max_lag)
    print(f"seeds {args.seeds}: {len(runs)} ascents, {sum(len(z) for z in runs)} epochs")
    print("lag s | rho x_L | rho y_L | rho z_L")
    for k in (1, 2, 5, 10, 30, 60, 100, 150, 200):
        if k <= args.fit_max_lag:
            print(f"{k:5d} | " + " | ".join(f"{v:.2f}" for v in rho[k]))
    fits = [fit_white_and_markov(rho[:, i], 1.0, args.fit_max_lag)
            for i in range(3)]
    for axis, (w, tau) in zip("xyz", fits, strict=True):
        print(f"{axis}_L: white share {w:.2f}, correlation time {tau:.0f} s")
    w, tau = fit_white_and_markov(rho.mean(axis=1), 1.0, args.fit_max_lag)
    print(f"pooled: white share {w:.2f}, correlation time {tau:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
