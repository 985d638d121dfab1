"""A strapdown INS standing on the pad: the Schuler oscillation of its horizontal error.

Reference: the closed form of a stationary inertial navigator's horizontal error after an
initial tilt dtheta, dx(t) = R dtheta (1 - cos(w_s t)) with w_s = sqrt(GM / r^3), the Schuler
frequency (Britting, "Inertial Navigation Systems Analysis", 1971, ch. 9; Titterton and Weston,
"Strapdown Inertial Navigation Technology", 2nd ed., section 12.3); at the Earth's surface the
period 2 pi / w_s is the seed paper's T_sh = 5064 s = 84.4 min.
"""

import math

import numpy as np
import pytest
from conftest import REFERENCE
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from scipy.optimize import minimize_scalar

from lvnav import messages as msg
from lvnav.builder import (
    add_navigation_error_monitor,
    add_plant,
    add_zero_input,
    launch_frame,
    onboard_model,
    plant_parameters,
)
from lvnav.earth import GM_M3_S2
from lvnav.frames import (
    quat_from_rotation_vector,
    quat_multiply,
    rotmat_from_pitch_yaw_roll,
    rotmat_to_quat,
)
from lvnav.models.grades import AccelerometerGrade, GyroGrade
from lvnav.navigation.strapdown import StrapdownNavigator
from lvnav.rng import element_rng
from lvnav.scenario import load_scenario
from lvnav.sensors.strapdown_imu import StrapdownImu

pytestmark = pytest.mark.slow  # every test here flies a reference diagram

PAD_HOLD_S = 7200.0
TILT_RAD = 1e-4  # the initial level error, about the pad frame's horizontal Z axis
SCHULER_PAPER_S = 5064.0  # the seed paper's T_sh (84.4 min)


def _stationary_ins(imu_hz: float):
    """Plant on the pad for PAD_HOLD_S, an error-free IMU and a navigator started with a tilt,
    the onboard gravity the truth's (so that the vertical channel is not driven)."""
    s = load_scenario(REFERENCE, [f"launch.pad_hold_s={PAD_HOLD_S}", "navigation=sins",
                                  "ins.onboard_model=truth", "simulation.log_period_s=10",
                                  f"rates.imu_hz={imu_hz}",
                                  f"rates.strapdown_navigation_hz={imu_hz}"])
    builder = DiagramBuilder()
    params = plant_parameters(s.vehicle, s.environment, s.dispersions, s.launch,
                              s.simulation.plant_mode, s.seed)
    frame, _ = launch_frame(s.launch)
    plant = add_plant(builder, params)
    for name, layout, port in (("no_tvc", msg.TVC_DEFLECTION, "tvc_deflection"),
                               ("no_roll", msg.ROLL_TORQUE, "roll_torque"),
                               ("no_racs", msg.ATTITUDE_TORQUE, "racs_torque"),
                               ("no_engine", msg.ENGINE_COMMAND, "engine_command"),
                               ("no_attitude", msg.ATTITUDE_COMMAND, "attitude_command")):
        add_zero_input(builder, name, layout, plant.GetInputPort(port))
    start = -PAD_HOLD_S
    period = 1.0 / imu_hz
    imu = builder.AddSystem(StrapdownImu(AccelerometerGrade.errors_off(),
                                         GyroGrade.errors_off(), period,
                                         element_rng(s.seed, "strapdown_imu"), start))
    onboard = onboard_model(s.ins, s.environment.gravity_zonal_degree, frame)
    R_LB = onboard.R_L_Lt(start) @ rotmat_from_pitch_yaw_roll(math.pi / 2, 0.0, 0.0)
    q_true = rotmat_to_quat(R_LB)
    # the tilt about the pad's horizontal Z axis at the start (Lt carried to the start, in L)
    tilt_L = onboard.R_L_Lt(start) @ np.array([0.0, 0.0, TILT_RAD])
    q_tilted = quat_multiply(quat_from_rotation_vector(tilt_L), q_true)
    nav = builder.AddSystem(StrapdownNavigator.on_pad(onboard, q_tilted, start, period_s=period,
                                                      offset_s=start,
                                                      vertical_aiding_until_s=0.0))
    builder.Connect(plant.GetOutputPort("sensed_integrals"), imu.GetInputPort("sensed_integrals"))
    builder.Connect(imu.GetOutputPort("measurement"), nav.GetInputPort("imu_measurement"))
    monitor = add_navigation_error_monitor(  # every 10 s (the log period), lag 0.5 / imu_hz
        builder, frame, s.simulation.log_period_s, start, 0.5 / imu_hz,
        truth_state=plant.GetOutputPort("truth_state"),
        nav_solution=nav.GetOutputPort("nav_solution"))
    diagram = builder.Build()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    ctx.SetTime(start)
    plant.set_initial_state(plant.GetMyMutableContextFromRoot(ctx))
    sim.Initialize()
    # Drake's loggers publish from t = 0 on; read the monitor between its samples instead
    monitor_ctx = monitor.GetMyContextFromRoot(ctx)
    port = monitor.GetOutputPort("navigation_error")
    ne = msg.NAVIGATION_ERROR
    rows = []
    for k in range(1, int(PAD_HOLD_S / 10.0)):
        sim.AdvanceTo(start + 10.0 * k + 0.75 / imu_hz)  # after the comparison at +0.5 / imu_hz
        rows.append(port.Eval(monitor_ctx).copy())
    data = np.array(rows)
    assert np.all(data[:, ne.index("valid")] == 1.0)
    t = data[:, ne.index("t")]
    dp_L = data[:, ne.dp_L]
    # the horizontal error in the Earth-carried pad frame Lt (X along the azimuth, Z across)
    dp_Lt = np.array([onboard.R_L_Lt(tk).T @ d for tk, d in zip(t, dp_L, strict=True)])
    return t - start, dp_Lt, frame


def _fit_period(t, y):
    """The period of y = a + b t + c cos(w t) + d sin(w t), least squares over w."""

    def residual(w):
        A = np.column_stack([np.ones_like(t), t, np.cos(w * t), np.sin(w * t)])
        coef, *_ = np.linalg.lstsq(A, y, rcond=None)
        return float(np.sum((A @ coef - y) ** 2))

    ws = 2 * math.pi / np.linspace(3000.0, 8000.0, 201)
    w0 = ws[int(np.argmin([residual(w) for w in ws]))]
    best = minimize_scalar(residual, bounds=(0.95 * w0, 1.05 * w0), method="bounded",
                           options={"xatol": 1e-10})
    return 2 * math.pi / best.x


def test_stationary_strapdown_ins_shows_the_schuler_period():
    # 10 Hz: at rest the mechanization's sampling error is far below the oscillation (the
    # Schuler period does not depend on the IMU rate), and two hours cost a tenth of 100 Hz
    t, dp_Lt, frame = _stationary_ins(imu_hz=10.0)
    # a tilt about Z_L drives the error along X (the azimuth direction)
    x = dp_Lt[:, 0]
    period = _fit_period(t, x)
    r = float(np.linalg.norm(frame.p_IL_I))
    closed_form = 2 * math.pi * math.sqrt(r**3 / GM_M3_S2)
    assert abs(period / SCHULER_PAPER_S - 1.0) < 0.01, period / 60.0
    assert abs(period / closed_form - 1.0) < 0.01, (period, closed_form)
    # the amplitude is the closed form's R dtheta (to the few per cent the Earth's rotation
    # of the forcing over two hours changes it)
    amplitude = 0.5 * (x.max() - x.min())
    assert amplitude == pytest.approx(r * TILT_RAD, rel=0.05)
    # and the vertical channel stayed quiet
    assert np.max(np.abs(dp_Lt[:, 1])) < 0.1 * amplitude
