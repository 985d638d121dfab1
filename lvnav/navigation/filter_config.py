"""The onboard filters' own assumptions: the ``filter`` section of a scenario.

The truth's sensor and GPS error settings (``ins``, ``gps``) say what the world does; this
section says what the onboard software *assumes* it does: the noise densities and sigmas of its
process and measurement models, which states it carries, its gates, and the receiver oscillator
it assumes. They are configured apart (DESIGN section 4): an onboard filter never reads the
truth's parameter objects. Where a field is left empty (``""`` or ``None``), its value comes
from the data sheet that the scenario names for the unit (the grade in ``ins``, the oscillator
in ``gps.receiver_clock``): a copy of the published figures, not the truth's drawn errors.

Units are SI, in the field names.
"""

import math
from dataclasses import asdict, dataclass, field, fields, replace

from lvnav.models.grades import AccelerometerGrade, GyroGrade, PlatformGrade
from lvnav.models.processes import OSCILLATORS as _OSCILLATOR_TABLE
from lvnav.models.processes import ClockParameters

OSCILLATORS = tuple(_OSCILLATOR_TABLE)
"""The oscillators whose data-sheet Allan coefficients the filters know."""

BIAS_MODELS = ("random_constant", "gauss_markov")


@dataclass
class GpsReceiverFilterConfig:
    """The receiver's own PVT filter (:class:`lvnav.navigation.gps_pvt.GpsPvtFilter`)."""

    acceleration_psd_m2_s3: float = 100.0  # white acceleration of the constant-velocity model
    ure_sigma_m: float = 0.5  # white range error added to the thermal sigmas (pad multipath)
    ure_fade_height_m: float = 300.0  # ... fading with this scale height above the pad
    rate_sigma_floor_m_s: float = 0.02  # added to the rate sigmas
    iono_model_sigma: float = 0.5  # relative error of the broadcast ionosphere (Klobuchar)
    tropo_model_sigma: float = 0.05  # relative error of the troposphere model
    range_bias_channels: int = 12  # signal-in-space bias states, one per channel (0: none)
    sis_sigma_m: float = 0.93  # signal-in-space range error per satellite (published SISRE)
    consider_range_errors: bool = True  # Schmidt-Kalman: the range errors considered
    multipath_zenith_sigma_m: float = 0.13  # the airframe's multipath (DO-229), not fading:
    multipath_horizon_sigma_m: float = 0.53  # zenith + horizon exp(-el / scale)
    multipath_elevation_scale_deg: float = 10.0
    iono_rate_sigma: float = 1.0  # relative errors of the modelled delays' rates (as tight)
    tropo_rate_sigma: float = 0.2
    gate_probability: float | None = 0.9999  # chi-square gates of each satellite and epoch,
    # with fault exclusion (null: none)


@dataclass
class FilterHealthConfig:
    """Each onboard filter's watch over its own health
    (:class:`lvnav.navigation.filter_health.HealthMonitor`, whose docstring defines the
    alarms) and the run's warning about the GPS aiding a filter had.

    Attributes:
        min_aided_fraction: the summary warns when a filter accepted GPS measurements for
            less than this share of the flight (never: always).
        nis_window_epochs: the NIS test's sliding window, epochs with accepted measurements.
        nis_probability: the two-sided probability of the window NIS's chi-square bounds.
        max_position_sigma_m, max_velocity_sigma_m_s: the covariance's ceilings per axis.
        divergence_epochs: epochs in a row with every measurement rejected, or with a NIS
            beyond ``divergence_nis_factor`` times its bound, that raise the divergence alarm.
        divergence_nis_factor: an epoch used with a NIS beyond this many times the high bound
            of its dof counts as bad (a filter feeding on fixes off by kilometres); one whose
            NIS is merely high (models too optimistic) does not.
        nis_low_alarm: test the window NIS's low bound too (a pessimistic filter; off: the
            receiver's filter is pessimistic on the pad by design).
    """

    min_aided_fraction: float = 0.5
    nis_window_epochs: int = 10
    nis_probability: float = 0.999
    max_position_sigma_m: float = 1.0e4
    max_velocity_sigma_m_s: float = 100.0
    divergence_epochs: int = 5
    divergence_nis_factor: float = 10.0
    nis_low_alarm: bool = False


@dataclass
class FilterConfig:
    """The GPS/INS integration filter's assumptions and options (``filter`` in a scenario).

    Attributes (the navigators' keyword options, :class:`lvnav.navigation.integrated.
    IntegratedNavigator`, where their meaning is written out):
        oscillator: the receiver oscillator the filters assume, "tcxo" or "ocxo"; "" takes
            the one the scenario's receiver carries (``gps.receiver_clock``), its data sheet.
        bias_model: the IMU bias states, "random_constant" or "gauss_markov".
        sigma_p0_m, sigma_v0_m_s: initial 1-sigma of the position and velocity errors.
        gate_probability: the chi-square gate of every update.
        covariance_period_s: the covariance time-update step.
        sigma_clock0_m, sigma_clock_drift0_m_s: the clock's initial sigmas (tight).
        ure_sigma_m, rate_sigma_floor_m_s: white range and rate errors (tight).
        correct_atmosphere: model the broadcast ionospheric and tropospheric delays (tight).
        loose_r_factor: R of a fix = factor times its covariance (loose schemes).
        aggressive_r_factor: the uses that share a fix's information (``loose_aggressive``);
            None: the covariance steps per GPS period.
        default_fix_sigma_m, default_fix_sigma_m_s: for a fix that carries no covariance.
        range_bias_channels, sis_sigma_m, sis_time_s: the tight filter's signal-in-space
            range-bias states (0 channels: none).
        iono_scale_sigma: the tight filter's k_I state (0: none).
        iono_scale_height_m: k_I decorrelates over this climb (a Gauss-Markov process in
            height; inf: a random constant).
        tropo_scale_sigma: the tight filter's k_T state, the troposphere model's relative
            error common to every ray (0: none).
        iono_ray_sigma, tropo_model_sigma: the tight filter's white range (and rate) error
            per ray, these fractions of the modelled ionospheric (beside k_I) and
            tropospheric delays (and of their rates).
        iono_ray_states: the rays' shares of the ionosphere's error as one state per range-bias
            channel (the ray's own k_I, prior iono_ray_sigma, decorrelating with k_I) instead
            of white.
        multipath_zenith_sigma_m, multipath_horizon_sigma_m, multipath_elevation_scale_deg:
            the tight filter's airframe multipath, a + b exp(-el / scale) (DO-229), white,
            beside ure_sigma_m.
        iono_rate_sigma, tropo_rate_sigma: the tight filter's white rate error per ray,
            these fractions of the modelled delays' rates.
        elevation_mask_deg: the tight filter uses no satellite below this elevation at its
            estimated position (0: none below the local horizontal; -90: every one).
        tropo_mask_deg, tropo_mask_height_m: ... and none below tropo_mask_deg while its
            estimated height is below tropo_mask_height_m (in the troposphere).
        fix_bias_sigma_m, fix_bias_time_s, fix_white_fraction: the loose schemes' fix-error
            states (None: their level from each fix).
        g_sensitivity_sigma: the strapdown's g-sensitivity states, (rad/s)/(m/s^2); None:
            the gyro data sheet's.
        accel_gain_time_s: the time over which the accelerometers' scale-factor and
            misalignment errors (in the process noise, not states) act as one constant error
            (None: the GPS period).
        gain_bias_kick: strapdown: when the specific force changes by df between covariance
            steps, the accelerometer bias states' variance grows by (sigma_gain |df|)^2 (their
            estimate holds the gain errors' share of the last thrust).
        drift_rate_psd: the platform's drift-rate random walk, (rad/s)^2/s; None: from the
            platform's data sheet (:func:`lvnav.navigation.integrated_platform.
            g_dependent_drift_psd`).
        strapdown_accelerometer, strapdown_gyro, platform: the IMU and platform grades the
            filter assumes (its process noise and initial bias sigmas, the pad alignment's
            attitude sigmas; for the platform also the expected drift its algorithm
            compensates); None: a copy of the grades the scenario gives in ``ins``, even
            with ``ins.errors_enabled: false`` (the truth's sensors are then error-free, the
            filter's assumptions are not). A strapdown grade given here is the filter's own:
            the fields it leaves out take the data sheet of ``ins.strapdown_unit``, not the
            ``ins`` overrides; a platform grade's take PlatformGrade's defaults.
        receiver: the receiver's own PVT filter.
        health: every onboard filter's health watch and the aiding warning.
        sigma_scale: the mismatch study's factor k (1: the design): every sensor error sigma
            the integration filter assumes is told k times its value (:func:`told_sigmas`).
    """

    oscillator: str = ""
    bias_model: str = "random_constant"
    sigma_p0_m: float = 10.0
    sigma_v0_m_s: float = 0.1
    gate_probability: float = 0.9999
    covariance_period_s: float = 0.1
    sigma_clock0_m: float = 3.0e4
    sigma_clock_drift0_m_s: float = 30.0
    ure_sigma_m: float = 0.5
    rate_sigma_floor_m_s: float = 0.02
    correct_atmosphere: bool = True
    loose_r_factor: float = 1.0
    aggressive_r_factor: float | None = None
    default_fix_sigma_m: float = 10.0
    default_fix_sigma_m_s: float = 0.5
    range_bias_channels: int = 12
    sis_sigma_m: float = 1.0
    sis_time_s: float = math.inf
    iono_scale_sigma: float = 0.5
    # the tight filter's margins (scenarios/vv01_lares.yaml gives each one's reasoning)
    iono_scale_height_m: float = 70.0e3  # the onboard Chapman layer's scale height
    iono_ray_sigma: float = 0.3  # [EST] a ray's share of Klobuchar's ~50 % rms beside k_I
    iono_ray_states: bool = True
    tropo_scale_sigma: float = 0.05  # DO-229: 0.12 m zenith over the model's 2.4 m
    tropo_model_sigma: float = 0.05  # ... per ray (0.12 m times the mapping function)
    multipath_zenith_sigma_m: float = 0.13  # DO-229 airborne multipath
    multipath_horizon_sigma_m: float = 0.53
    multipath_elevation_scale_deg: float = 10.0
    iono_rate_sigma: float = 1.0  # the slope of a one-layer profile: as uncertain as itself
    tropo_rate_sigma: float = 0.2  # [EST]
    elevation_mask_deg: float = 0.0
    tropo_mask_deg: float = 5.0  # in the troposphere, where the mapping functions part
    tropo_mask_height_m: float = 40.0e3
    fix_bias_sigma_m: float | None = None
    fix_bias_time_s: float = 400.0
    fix_white_fraction: float = 0.37
    g_sensitivity_sigma: float | None = None
    accel_gain_time_s: float | None = 5.0  # [EST] while the bias states learn f x SF
    gain_bias_kick: bool = True
    drift_rate_psd: float | None = None
    strapdown_accelerometer: AccelerometerGrade | None = None
    strapdown_gyro: GyroGrade | None = None
    platform: PlatformGrade | None = None
    receiver: GpsReceiverFilterConfig = field(default_factory=GpsReceiverFilterConfig)
    health: FilterHealthConfig = field(default_factory=FilterHealthConfig)
    sigma_scale: float = 1.0

    def options(self) -> dict:
        """The integrated navigators' keyword options (the filter's own, not the INS's)."""
        d = asdict(self)
        for key in ("oscillator", "bias_model", "sigma_p0_m", "sigma_v0_m_s", "receiver",
                    "g_sensitivity_sigma", "drift_rate_psd", "default_fix_sigma_m",
                    "default_fix_sigma_m_s", "strapdown_accelerometer", "strapdown_gyro",
                    "platform", "sigma_scale", "health"):
            d.pop(key)
        d["default_fix_sigmas"] = (self.default_fix_sigma_m, self.default_fix_sigma_m_s)
        d["health"] = self.health
        return d


SCALED_FILTER_SIGMAS = (
    "ure_sigma_m", "rate_sigma_floor_m_s", "default_fix_sigma_m", "default_fix_sigma_m_s",
    "sis_sigma_m", "iono_scale_sigma", "iono_ray_sigma", "tropo_scale_sigma",
    "tropo_model_sigma", "multipath_zenith_sigma_m", "multipath_horizon_sigma_m",
    "iono_rate_sigma", "tropo_rate_sigma", "fix_bias_sigma_m", "g_sensitivity_sigma")
"""The :class:`FilterConfig` sigmas that :func:`told_sigmas` scales by k (the PSD
``drift_rate_psd`` and the fix's ``loose_r_factor`` and ``aggressive_r_factor``, variances, by
k^2)."""

_GRADE_TERMS = ("bias", "vrw", "arw", "sigma", "scale_factor", "misalignment", "g_sensitivity",
                "nonlinearity", "drift_deg_h", "noise")


def _scaled_grade(grade, k: float):
    """A copy of a sensor grade with every error term (biases, noises, scale factors,
    misalignments, drift sigmas) times k; times, the dead band, the switches and the platform's
    expected drifts (the preprocessor's known systematic part, not a sigma) unchanged."""
    scaled = {f.name: k * getattr(grade, f.name) for f in fields(grade)
              if f.type is float and "expected" not in f.name
              and any(term in f.name for term in _GRADE_TERMS)}
    return replace(grade, **scaled)


def told_sigmas(config: FilterConfig, accelerometer: AccelerometerGrade, gyro: GyroGrade,
                platform: PlatformGrade, oscillator: ClockParameters):
    """The integration filter's assumptions with every sensor error sigma told
    ``config.sigma_scale`` (k) times its design value: the mismatch study of a filter whose
    error models are too small (k < 1) or too large (k > 1), its covariances Q and R and its
    bias priors then k^2 times the design's (issue 17).

    Scaled: the IMU grades' error terms (hence also the pad alignment's attitude sigmas that
    follow from them), the receiver oscillator's Allan coefficients h0 and h-2 (k^2), and the
    GPS error sigmas of :data:`SCALED_FILTER_SIGMAS`. Not scaled: the pad's position, velocity
    and clock priors (what is known at switch-on, not an error model), correlation times,
    gates, masks and the receiver's own PVT filter (the receiver's, not the integration
    filter's). Returns (config, accelerometer, gyro, platform, oscillator); k = 1 returns the
    arguments themselves.
    """
    k = float(config.sigma_scale)
    if k == 1.0:
        return config, accelerometer, gyro, platform, oscillator
    sigmas = {name: k * getattr(config, name) for name in SCALED_FILTER_SIGMAS
              if getattr(config, name) is not None}
    variances = {name: k * k * getattr(config, name)
                 for name in ("drift_rate_psd", "loose_r_factor", "aggressive_r_factor")
                 if getattr(config, name) is not None}
    return (replace(config, **sigmas, **variances), _scaled_grade(accelerometer, k),
            _scaled_grade(gyro, k), _scaled_grade(platform, k),
            replace(oscillator, h0=k * k * oscillator.h0,
                    h_minus2=k * k * oscillator.h_minus2,
                    name=f"{oscillator.name} x{k:g} sigma"))
