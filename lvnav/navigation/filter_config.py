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
from dataclasses import asdict, dataclass, field

from lvnav.models.grades import AccelerometerGrade, GyroGrade, PlatformGrade
from lvnav.models.processes import OSCILLATORS as _OSCILLATOR_TABLE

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
        fix_bias_sigma_m, fix_bias_time_s, fix_white_fraction: the loose schemes' fix-error
            states (None: their level from each fix).
        g_sensitivity_sigma: the strapdown's g-sensitivity states, (rad/s)/(m/s^2); None:
            the gyro data sheet's.
        drift_rate_psd: the platform's drift-rate random walk, (rad/s)^2/s; None: from the
            platform's data sheet (:func:`lvnav.navigation.integrated_platform.
            g_dependent_drift_psd`).
        strapdown_accelerometer, strapdown_gyro, platform: the IMU and platform grades the
            filter assumes (its process noise and initial bias sigmas, the pad alignment's
            attitude sigmas; for the platform also the expected drift its algorithm
            compensates); None: a copy of the data sheet the scenario names in ``ins``, even
            with ``ins.errors_enabled: false`` (the truth's sensors are then error-free, the
            filter's assumptions are not). A grade given here is a whole grade: the fields it
            leaves out take the grade's defaults, not the ``ins`` values.
        receiver: the receiver's own PVT filter.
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
    fix_bias_sigma_m: float | None = None
    fix_bias_time_s: float = 400.0
    fix_white_fraction: float = 0.37
    g_sensitivity_sigma: float | None = None
    drift_rate_psd: float | None = None
    strapdown_accelerometer: AccelerometerGrade | None = None
    strapdown_gyro: GyroGrade | None = None
    platform: PlatformGrade | None = None
    receiver: GpsReceiverFilterConfig = field(default_factory=GpsReceiverFilterConfig)

    def options(self) -> dict:
        """The integrated navigators' keyword options (the filter's own, not the INS's)."""
        d = asdict(self)
        for key in ("oscillator", "bias_model", "sigma_p0_m", "sigma_v0_m_s", "receiver",
                    "g_sensitivity_sigma", "drift_rate_psd", "default_fix_sigma_m",
                    "default_fix_sigma_m_s", "strapdown_accelerometer", "strapdown_gyro",
                    "platform"):
            d.pop(key)
        d["default_fix_sigmas"] = (self.default_fix_sigma_m, self.default_fix_sigma_m_s)
        return d
