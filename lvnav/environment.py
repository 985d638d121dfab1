"""The truth's atmosphere of one run: density dispersion, wind and gusts, turbulence.

Summary
    What the truth model flies through beyond the standard atmosphere
    (:mod:`lvnav.models.standard_atmosphere`): a multiplicative density dispersion for Monte
    Carlo runs, and a wind model (mean profile, discrete 1-cosine gusts, frozen Dryden
    turbulence) in local ENU. The onboard software knows none of them: it carries the nominal
    atmosphere, no wind.

Assumptions and limitations
    - Wind and turbulence are frozen fields of geometric altitude; ``t_s`` is accepted for the
      interface and not used.
    - The dispersion and the turbulence along altitude are Gauss-Markov processes sampled
      exactly on a uniform grid (:class:`lvnav.models.processes.GaussMarkov`, the lateral
      Dryden components a second-order shaping filter) and linearly interpolated.

User guide
    >>> rng = np.random.default_rng(1)
    >>> dispersion = DensityDispersion.draw(rng, sigma=0.05, correlation_length_m=5e3)
    >>> factor = dispersion.factor(10e3)             # times the standard density
    >>> wind = WindModel(MeanWindProfile([0.0, 12e3], [5.0, 40.0], [270.0, 260.0]), [], None)
    >>> east, north, up = wind.wind_enu(10e3)

Every random draw takes a ``numpy.random.Generator``; nothing uses the global ``np.random``.
Every object holds plain attributes (floats and lists) and pickles.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from collections.abc import Sequence

import numpy as np

from lvnav.models.processes import GaussMarkov, ar1_filter
from lvnav.tables import interp

# ---------------------------------------------------------------------------------------------
# Shared helpers of the random fields
# ---------------------------------------------------------------------------------------------


def _require_generator(rng) -> None:
    if not isinstance(rng, np.random.Generator):
        raise TypeError(
            "rng must be a numpy.random.Generator (e.g. numpy.random.default_rng(seed)), "
            f"not {type(rng).__name__}"
        )


def _require_positive(**values: float) -> None:
    for name, value in values.items():
        if not (math.isfinite(value) and value > 0.0):
            raise ValueError(f"{name} must be positive and finite, got {value!r}")


def _require_non_negative(**values: float) -> None:
    for name, value in values.items():
        if not (math.isfinite(value) and value >= 0.0):
            raise ValueError(f"{name} must be non-negative and finite, got {value!r}")


def _strictly_increasing(name: str, values: np.ndarray) -> None:
    bad = np.flatnonzero(np.diff(values) <= 0.0)
    if bad.size:
        k = int(bad[0]) + 1
        raise ValueError(
            f"{name} must be strictly increasing: {name}[{k}] = {values[k]:g} does not exceed "
            f"{name}[{k - 1}] = {values[k - 1]:g}"
        )


def _stationary_sequence(rng: np.random.Generator, count: int, process: GaussMarkov,
                         step_m: float) -> np.ndarray:
    """``count`` nodes ``step_m`` apart of a Gauss-Markov process along altitude, exact AR(1),
    started from its stationary N(0, sigma^2) (``count`` standard normals, the first for the
    start)."""
    w = rng.standard_normal(count)
    return process.sequence(step_m, w[1:], process.sigma * w[0])


# ---------------------------------------------------------------------------------------------
# Density dispersion
# ---------------------------------------------------------------------------------------------


class DensityDispersion:
    """Multiplicative density profile 1 + delta(h), frozen for one run.

    delta is a zero-mean first-order Gauss-Markov process in altitude, sampled exactly on a
    uniform grid from 0 to ``top_m`` (AR(1), stationary from the first node) and linearly
    interpolated; the factor is clamped to at least 0.2 at the nodes. Below the grid it keeps
    the first value, above it the last.

    Args:
        altitude_m: strictly increasing altitude nodes [m].
        factor: density factor at each node [-], positive.
    """

    MIN_FACTOR = 0.2
    """Lower clamp of the factor [-]."""

    def __init__(self, altitude_m: Sequence[float], factor: Sequence[float]):
        z = np.asarray(altitude_m, dtype=float).ravel()
        f = np.asarray(factor, dtype=float).ravel()
        if z.size == 0 or z.size != f.size:
            raise ValueError("altitude_m and factor must be non-empty and of equal length")
        if not (np.all(np.isfinite(z)) and np.all(np.isfinite(f)) and np.all(f > 0.0)):
            raise ValueError("altitude_m must be finite and factor finite and positive")
        _strictly_increasing("altitude_m", z)
        self._altitude_m = z.tolist()
        self._factor = f.tolist()

    @classmethod
    def nominal(cls) -> DensityDispersion:
        """The undispersed profile: factor 1 at every altitude."""
        return cls([0.0], [1.0])

    @classmethod
    def draw(
        cls,
        rng: np.random.Generator,
        sigma: float,
        correlation_length_m: float,
        top_m: float = 200e3,
        step_m: float = 250.0,
    ) -> DensityDispersion:
        """Draw a profile.

        Args:
            rng: the generator of this random element.
            sigma: standard deviation of delta [-] (0.05 is a 5 % 1-sigma dispersion).
            correlation_length_m: correlation length L of delta in altitude [m];
                phi = exp(-step_m / L).
            top_m: top of the sampled grid [m]; the factor is constant above.
            step_m: grid step [m].
        """
        _require_generator(rng)
        _require_non_negative(sigma=sigma)
        _require_positive(correlation_length_m=correlation_length_m, top_m=top_m, step_m=step_m)
        count = math.ceil(top_m / step_m) + 1
        altitude = step_m * np.arange(count)
        delta = _stationary_sequence(rng, count, GaussMarkov(sigma, correlation_length_m), step_m)
        return cls(altitude, np.maximum(1.0 + delta, cls.MIN_FACTOR))

    def factor(self, altitude_m: float) -> float:
        """Density factor at one altitude [-]; plain float arithmetic.

        Args:
            altitude_m: geometric altitude [m].
        """
        return interp(self._altitude_m, self._factor, altitude_m)

    def factor_array(self, altitude_m) -> np.ndarray:
        """Density factor at an array of altitudes [-] (for plots and tests).

        Args:
            altitude_m: geometric altitudes [m].
        """
        return np.interp(altitude_m, self._altitude_m, self._factor)


# ---------------------------------------------------------------------------------------------
# Wind
# ---------------------------------------------------------------------------------------------


def _towards_unit_vector(direction_from_deg: float) -> tuple[float, float]:
    """East and north components of the unit vector a wind FROM this direction blows towards."""
    psi = math.radians(direction_from_deg)
    return -math.sin(psi), -math.cos(psi)


class MeanWindProfile:
    """Mean horizontal wind as a table of altitude, in the meteorological convention.

    The east and north components are interpolated linearly in altitude (not speed and
    direction); the vertical component is zero; beyond the ends of the table the wind is
    constant.

    Args:
        altitude_m: geometric altitudes of the table [m], strictly increasing.
        speed_m_s: horizontal wind speed at each altitude [m/s], non-negative.
        direction_from_deg: direction the wind blows FROM at each altitude, clockwise from
            north [deg] (0: a north wind, blowing towards the south).

    Raises:
        ValueError: lengths differ, the table is empty, a value is not finite, a speed is
            negative, or the altitudes are not strictly increasing.
    """

    def __init__(
        self,
        altitude_m: Sequence[float],
        speed_m_s: Sequence[float],
        direction_from_deg: Sequence[float],
    ):
        z = np.asarray(altitude_m, dtype=float).ravel()
        speed = np.asarray(speed_m_s, dtype=float).ravel()
        direction = np.asarray(direction_from_deg, dtype=float).ravel()
        if not z.size == speed.size == direction.size:
            raise ValueError(
                "altitude_m, speed_m_s and direction_from_deg must have equal lengths, got "
                f"{z.size}, {speed.size}, {direction.size}"
            )
        if z.size == 0:
            raise ValueError("the wind table is empty")
        for name, values in (
            ("altitude_m", z),
            ("speed_m_s", speed),
            ("direction_from_deg", direction),
        ):
            if not np.all(np.isfinite(values)):
                raise ValueError(f"{name} must be finite")
        if np.any(speed < 0.0):
            raise ValueError("speed_m_s must be non-negative (direction_from_deg gives the sense)")
        _strictly_increasing("altitude_m", z)
        psi = np.radians(direction)
        self._altitude_m = z.tolist()
        self._east = (-speed * np.sin(psi)).tolist()
        self._north = (-speed * np.cos(psi)).tolist()

    def wind_enu(self, altitude_m: float) -> tuple[float, float, float]:
        """Wind velocity (east, north, up) at one altitude [m/s]; plain float arithmetic.

        Args:
            altitude_m: geometric altitude [m].
        """
        z = self._altitude_m
        if altitude_m <= z[0]:
            return self._east[0], self._north[0], 0.0
        if altitude_m >= z[-1]:
            return self._east[-1], self._north[-1], 0.0
        i = bisect_right(z, altitude_m) - 1
        w = (altitude_m - z[i]) / (z[i + 1] - z[i])
        east, north = self._east, self._north
        return (
            east[i] + w * (east[i + 1] - east[i]),
            north[i] + w * (north[i + 1] - north[i]),
            0.0,
        )

    def wind_enu_array(self, altitude_m) -> np.ndarray:
        """Wind velocity at an array of altitudes [m/s], shape (..., 3) as (east, north, up).

        Args:
            altitude_m: geometric altitudes [m].
        """
        h = np.asarray(altitude_m, dtype=float)
        east = np.interp(h, self._altitude_m, self._east)
        north = np.interp(h, self._altitude_m, self._north)
        return np.stack([east, north, np.zeros_like(east)], axis=-1)


class DiscreteGust:
    """Discrete 1-cosine horizontal gust in altitude (MIL-HDBK-1797 / MIL-F-8785C shape).

    v(x) = (A / 2) (1 - cos(pi x / d_m)) for 0 <= x <= 2 d_m, with x = h - h0 and
    2 d_m = ``length_m``; zero outside. The peak A is at the middle, h0 + d_m. The gust blows
    horizontally, FROM ``direction_from_deg``.

    Args:
        start_altitude_m: h0, geometric altitude where the gust begins [m].
        length_m: 2 d_m, the gust's full extent in altitude [m], positive.
        amplitude_m_s: A, the peak gust speed [m/s].
        direction_from_deg: direction the gust blows FROM, clockwise from north [deg].
    """

    def __init__(
        self,
        start_altitude_m: float,
        length_m: float,
        amplitude_m_s: float,
        direction_from_deg: float,
    ):
        _require_positive(length_m=length_m)
        for name, value in (
            ("start_altitude_m", start_altitude_m),
            ("amplitude_m_s", amplitude_m_s),
            ("direction_from_deg", direction_from_deg),
        ):
            if not math.isfinite(value):
                raise ValueError(f"{name} must be finite, got {value!r}")
        self.start_altitude_m = float(start_altitude_m)
        self.length_m = float(length_m)
        self.amplitude_m_s = float(amplitude_m_s)
        self.direction_from_deg = float(direction_from_deg)
        self._wavenumber = 2.0 * math.pi / self.length_m  # pi / d_m [rad/m]
        self._east_unit, self._north_unit = _towards_unit_vector(self.direction_from_deg)

    def speed(self, altitude_m: float) -> float:
        """Gust speed along its direction at one altitude [m/s].

        Args:
            altitude_m: geometric altitude [m].
        """
        x = altitude_m - self.start_altitude_m
        if x <= 0.0 or x >= self.length_m:
            return 0.0
        return 0.5 * self.amplitude_m_s * (1.0 - math.cos(self._wavenumber * x))

    def wind_enu(self, altitude_m: float) -> tuple[float, float, float]:
        """Gust velocity (east, north, up) at one altitude [m/s].

        Args:
            altitude_m: geometric altitude [m].
        """
        v = self.speed(altitude_m)
        return v * self._east_unit, v * self._north_unit, 0.0

    def wind_enu_array(self, altitude_m) -> np.ndarray:
        """Gust velocity at an array of altitudes [m/s], shape (..., 3).

        Args:
            altitude_m: geometric altitudes [m].
        """
        x = np.asarray(altitude_m, dtype=float) - self.start_altitude_m
        inside = (x > 0.0) & (x < self.length_m)
        v = np.where(inside, 0.5 * self.amplitude_m_s * (1.0 - np.cos(self._wavenumber * x)), 0.0)
        return np.stack([v * self._east_unit, v * self._north_unit, np.zeros_like(v)], axis=-1)


def _dryden_lateral_model(
    length_m: float, step_m: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Exact discretization of the unit-variance lateral Dryden shaping filter along a path.

    The filter (1 + sqrt(3) L s) / (1 + L s)^2 in the path Laplace variable s [1/m] is realized
    in Jordan form with a = 1/L: x1' = -a x1 + x2, x2' = -a x2 + white noise, output
    y = C x with C = [a^1.5 (1 - sqrt 3), sqrt(3 a)], so that its one-sided PSD is
    (L / pi) (1 + 3 (L Omega)^2) / (1 + (L Omega)^2)^2 and its autocorrelation
    (1 - xi / (2 L)) exp(-xi / L).

    Returns:
        Phi (2x2) transition over ``step_m``, Qd (2x2) covariance of the discrete noise,
        P (2x2) stationary state covariance, C (2,) output row.
    """
    a = 1.0 / length_m
    phi = math.exp(-a * step_m)
    transition = phi * np.array([[1.0, step_m], [0.0, 1.0]])
    stationary = np.array(
        [[1.0 / (4.0 * a**3), 1.0 / (4.0 * a * a)], [1.0 / (4.0 * a * a), 0.5 / a]]
    )
    noise = stationary - transition @ stationary @ transition.T
    output = np.array([a**1.5 * (1.0 - math.sqrt(3.0)), math.sqrt(3.0 * a)])
    return transition, noise, stationary, output


def _dryden_lateral_sequence(
    rng: np.random.Generator, count: int, length_m: float, step_m: float, sigma: float
) -> np.ndarray:
    """Stationary samples of the lateral Dryden process with standard deviation sigma."""
    transition, noise, stationary, output = _dryden_lateral_model(length_m, step_m)
    phi = transition[0, 0]
    start = np.linalg.cholesky(stationary) @ rng.standard_normal(2)
    # Qd is positive definite but badly scaled for small steps; factor it through its
    # eigen-decomposition, which stays exact where Cholesky might lose definiteness.
    eigenvalues, eigenvectors = np.linalg.eigh(noise)
    factor = eigenvectors * np.sqrt(np.clip(eigenvalues, 0.0, None))
    w = factor @ rng.standard_normal((2, count - 1))
    # x2[k+1] = phi x2[k] + w2[k];  x1[k+1] = phi x1[k] + phi step x2[k] + w1[k].
    drive2 = np.empty(count)
    drive2[0] = start[1]
    drive2[1:] = w[1]
    x2 = ar1_filter(phi, drive2)
    drive1 = np.empty(count)
    drive1[0] = start[0]
    drive1[1:] = transition[0, 1] * x2[:-1] + w[0]
    x1 = ar1_filter(phi, drive1)
    return sigma * (output[0] * x1 + output[1] * x2)


class DrydenTurbulence:
    """Frozen Dryden turbulence as a spatial field along altitude, which the vehicle climbs.

    Each component is a stationary random sequence on a uniform altitude grid from 0 to
    ``top_m``, generated by the exact discretization of the Dryden spatial shaping filter
    driven by white noise along the altitude coordinate:

    - u, first order, PSD sigma_u^2 (2 L_u / pi) / (1 + (L_u Omega)^2), autocorrelation
      sigma_u^2 exp(-xi / L_u) (exact AR(1));
    - v and w, the second-order lateral form, PSD
      sigma^2 (L / pi) (1 + 3 (L Omega)^2) / (1 + (L Omega)^2)^2, autocorrelation
      sigma^2 (1 - xi / (2 L)) exp(-xi / L);

    with Omega the spatial frequency [rad/m]. Components are linearly interpolated between
    nodes, faded out with a raised cosine over the top 10 % of the grid, and zero above
    ``top_m``; below the grid they keep the first node's value.

    Axes: u is horizontal along azimuth ``u_azimuth_deg`` (clockwise from north, default 90:
    east), v is horizontal, 90 deg to the left of u (north by default), w is up; (u, v, w) is
    right-handed. To align u with the mean wind, pass the azimuth it blows towards.

    Args:
        altitude_m: uniform altitude nodes [m], strictly increasing.
        east_m_s, north_m_s, up_m_s: components at the nodes, taper included [m/s].
        top_m: altitude above which the turbulence is zero [m].
    """

    FADE_FRACTION = 0.1
    """Fraction of the grid at its top over which the field fades to zero [-]."""

    def __init__(
        self,
        altitude_m: Sequence[float],
        east_m_s: Sequence[float],
        north_m_s: Sequence[float],
        up_m_s: Sequence[float],
        top_m: float,
    ):
        z = np.asarray(altitude_m, dtype=float).ravel()
        components = [np.asarray(c, dtype=float).ravel() for c in (east_m_s, north_m_s, up_m_s)]
        if z.size < 2 or any(c.size != z.size for c in components):
            raise ValueError("altitude_m and the components need equal lengths of at least 2")
        _strictly_increasing("altitude_m", z)
        self._altitude_m = z.tolist()
        self._east, self._north, self._up = (c.tolist() for c in components)
        self.top_m = float(top_m)

    @classmethod
    def draw(
        cls,
        rng: np.random.Generator,
        sigma_u_m_s: float,
        sigma_v_m_s: float,
        sigma_w_m_s: float,
        length_u_m: float,
        length_v_m: float,
        length_w_m: float,
        top_m: float,
        step_m: float = 10.0,
        *,
        u_azimuth_deg: float = 90.0,
    ) -> DrydenTurbulence:
        """Draw a turbulence field.

        Args:
            rng: the generator of this random element; u, v, w are drawn in that order.
            sigma_u_m_s, sigma_v_m_s, sigma_w_m_s: standard deviations of the components [m/s].
            length_u_m, length_v_m, length_w_m: Dryden scale lengths L_u, L_v, L_w [m].
            top_m: top of the field [m]; zero above.
            step_m: grid step [m]; much smaller than the scale lengths.
            u_azimuth_deg: azimuth of the u axis, clockwise from north [deg]; 90 is east.
        """
        _require_generator(rng)
        _require_non_negative(
            sigma_u_m_s=sigma_u_m_s, sigma_v_m_s=sigma_v_m_s, sigma_w_m_s=sigma_w_m_s
        )
        _require_positive(
            length_u_m=length_u_m,
            length_v_m=length_v_m,
            length_w_m=length_w_m,
            top_m=top_m,
            step_m=step_m,
        )
        count = math.ceil(top_m / step_m) + 1
        altitude = np.minimum(step_m * np.arange(count), top_m)
        altitude[-1] = top_m
        u = _stationary_sequence(rng, count, GaussMarkov(sigma_u_m_s, length_u_m), step_m)
        v = _dryden_lateral_sequence(rng, count, length_v_m, step_m, sigma_v_m_s)
        w = _dryden_lateral_sequence(rng, count, length_w_m, step_m, sigma_w_m_s)
        fade_start = (1.0 - cls.FADE_FRACTION) * top_m
        x = np.clip((altitude - fade_start) / (top_m - fade_start), 0.0, 1.0)
        taper = 0.5 * (1.0 + np.cos(np.pi * x))
        psi = math.radians(u_azimuth_deg)
        east = taper * (u * math.sin(psi) - v * math.cos(psi))
        north = taper * (u * math.cos(psi) + v * math.sin(psi))
        return cls(altitude, east, north, taper * w, top_m)

    def wind_enu(self, altitude_m: float) -> tuple[float, float, float]:
        """Turbulence velocity (east, north, up) at one altitude [m/s]; plain float arithmetic.

        Args:
            altitude_m: geometric altitude [m].
        """
        z = self._altitude_m
        if altitude_m >= self.top_m:
            return 0.0, 0.0, 0.0
        if altitude_m <= z[0]:
            return self._east[0], self._north[0], self._up[0]
        i = bisect_right(z, altitude_m) - 1
        w = (altitude_m - z[i]) / (z[i + 1] - z[i])
        east, north, up = self._east, self._north, self._up
        return (
            east[i] + w * (east[i + 1] - east[i]),
            north[i] + w * (north[i + 1] - north[i]),
            up[i] + w * (up[i + 1] - up[i]),
        )

    def wind_enu_array(self, altitude_m) -> np.ndarray:
        """Turbulence velocity at an array of altitudes [m/s], shape (..., 3).

        Args:
            altitude_m: geometric altitudes [m].
        """
        h = np.asarray(altitude_m, dtype=float)
        below_top = h < self.top_m
        columns = [
            np.where(below_top, np.interp(h, self._altitude_m, c), 0.0)
            for c in (self._east, self._north, self._up)
        ]
        return np.stack(columns, axis=-1)


class WindModel:
    """Wind of one run in local ENU: mean profile + discrete gusts + frozen turbulence [m/s].

    Args:
        mean: the mean wind profile, or None for none.
        gusts: discrete gusts, summed.
        turbulence: frozen Dryden turbulence, or None for none.
    """

    def __init__(
        self,
        mean: MeanWindProfile | None = None,
        gusts: Sequence[DiscreteGust] = (),
        turbulence: DrydenTurbulence | None = None,
    ):
        self.mean = mean
        self.gusts = list(gusts)
        self.turbulence = turbulence

    @classmethod
    def calm(cls) -> WindModel:
        """No wind at all."""
        return cls(None, [], None)

    def wind_enu(self, altitude_m: float, t_s: float = 0.0) -> tuple[float, float, float]:
        """Wind velocity (east, north, up) [m/s] at one altitude; plain float arithmetic.

        Args:
            altitude_m: geometric altitude [m].
            t_s: time from lift-off [s]; the fields are frozen, so it is not used.
        """
        east = north = up = 0.0
        if self.mean is not None:
            east, north, up = self.mean.wind_enu(altitude_m)
        for gust in self.gusts:
            v = gust.speed(altitude_m)
            if v != 0.0:
                east += v * gust._east_unit
                north += v * gust._north_unit
        if self.turbulence is not None:
            te, tn, tu = self.turbulence.wind_enu(altitude_m)
            east += te
            north += tn
            up += tu
        return east, north, up

    def wind_enu_array(self, altitude_m) -> np.ndarray:
        """Wind velocity at an array of altitudes [m/s], shape (..., 3) (for plots).

        Args:
            altitude_m: geometric altitudes [m].
        """
        h = np.asarray(altitude_m, dtype=float)
        total = np.zeros(h.shape + (3,))
        parts = [self.mean, *self.gusts, self.turbulence]
        for part in parts:
            if part is not None:
                total += part.wind_enu_array(h)
        return total
