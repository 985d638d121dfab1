# VV01: Vega's maiden flight, 13 February 2012, Kourou ELV pad: LARES (about 400 kg) to a
# 1450 km circular orbit at 71.5 deg, the seed paper's "first mission". The reference scenario of
# every acceptance figure.
#
# Sources, named per value below:
#   [ESA]    ESA "Vega elements" and "Vega launch vehicle" fact pages (height 30 m, diameter 3 m,
#            lift-off mass 137 t, stage propellant and dry masses, Isp, burn times).
#   [TL]     ESA VV01 launch timeline as published for the flight (event times).
#   [RUAG]   fairing data quoted in press (about 470 kg, 2.6 m diameter, 7.88 m tall).
#   [SITE]   Kourou ELV pad coordinates (5.236 N, 52.775 W, about 20 m).
#   [PAPER]  the seed paper (mission: 400 kg, 1450 km, 71.5 deg).
#   [LARES]  Paolozzi, Ciufolini, Flamini et al., "LARES is in orbit! Some aspects of the
#            mission" (IAC 2012): the LARES satellite with its separation and support systems
#            took about 95 % of Vega's launch capability to this orbit.
#   [EST]    an engineering estimate where no public value exists; the reasoning is given.
# Public sources disagree by a few percent; every number is approximate.

name: vv01_lares
seed: 1
# What guidance and the autopilot fly on: "sins" (Vega's avionics carry a strapdown inertial
# reference unit), "gsp" (the paper's gyro-stabilized platform) or "perfect" (the truth, to
# check guidance alone).
navigation: sins
# The GPS/INS integration the navigation solution comes from: "none" (the INS alone),
# "uncoupled", "loose", "loose_aggressive" or "tight" (the paper's section II).
integration: none

launch:
  epoch_utc: "2012-02-13T10:00:00Z"  # [TL] lift-off 10:00:00 UTC (07:00 local)
  site:
    latitude_deg: 5.236      # [SITE] geodetic
    longitude_deg: -52.775   # [SITE]
    height_m: 20.0           # [SITE]
  # Inertial launch azimuth for a 71.5 deg orbit from 5.236 N: sin(Az) = cos(i) / cos(lat)
  # (spherical trigonometry); the guidance of later issues steers the plane itself.
  azimuth_deg: 18.58
  pad_hold_s: 0.0

target_orbit:                # [PAPER], [TL]
  perigee_altitude_km: 1450.0
  apogee_altitude_km: 1450.0
  inclination_deg: 71.5

vehicle:
  # Stations are distances from the nose tip, positive aft, from stacking the published stage
  # lengths under the fairing to the 30 m overall height [ESA]. The lift-off mass is 137 t [ESA]:
  # the 0.95 t that the stage figures and the payload stack leave out is taken as the first
  # stage's ([EST]: its interstage to the Z23, skirts, nozzle extension and harness), dropped
  # with it.
  stages:
    - name: P80
      kind: solid
      propellant_mass_kg: 88365.0     # [ESA]
      # [ESA] 7330 + 954 not in the stage figures [EST]: the rest of the 137 t lift-off mass
      # [ESA] once the payload stack below is counted (2054 with a 400 kg payload before)
      dry_mass_kg: 8284.0
      vacuum_isp_s: 280.0             # [ESA]
      nozzle_exit_area_m2: 2.9        # [EST] expansion ratio 16 [ESA] at p_c about 9.5 MPa
      # Vacuum thrust against time from ignition. Shape [EST] after the published P80FW trace
      # (fast rise to a plateau near 2.7 MN [ESA: 3040 kN vac max] held through maximum dynamic
      # pressure, then regressive, tail-off), chosen so that the flight passes Mach 1 near
      # 31 s and maximum dynamic pressure near 50 s [TL: 30.7 s, 53 s]; scaled so that the
      # total impulse is propellant * g0 * Isp. Burnout at 113.5 s; separation 114.8 s [TL].
      thrust_time_s: [0, 0.5, 3, 10, 20, 30, 40, 50, 60, 70, 80, 90, 97, 103, 107, 110, 113.5]
      vacuum_thrust_N: [2.388e+06, 2.618e+06, 2.664e+06, 2.71e+06, 2.71e+06, 2.71e+06,
                        2.71e+06, 2.71e+06, 2.526e+06, 2.159e+06, 1.837e+06, 1.607e+06,
                        1.378e+06, 8.726e+05, 4.134e+05, 1.194e+05, 0]
      ignition_delay_s: 0.0           # lift-off
      separation_delay_s: 1.3         # [TL] separation at 114.8 s
      top_station_m: 18.3             # [ESA] 30 m - 11.7 m
      length_m: 11.7                  # [ESA]
      diameter_m: 3.0                 # [ESA]
      nozzle_pivot_above_base_m: 1.5  # [EST] submerged flexible-joint nozzle
      max_deflection_deg: 6.5         # [EST] typical of flex-seal TVC
      max_deflection_rate_deg_s: 20.0 # [EST]
    - name: Z23
      kind: solid
      propellant_mass_kg: 24000.0     # [ESA]
      dry_mass_kg: 1935.0             # [ESA]
      vacuum_isp_s: 287.5             # [ESA]
      nozzle_exit_area_m2: 1.7        # [EST] expansion ratio 25 [ESA]
      # Shape [EST] after the published Zefiro 23 trace (peak near 1.2 MN [ESA: 1196 kN max],
      # 77 s main burn [ESA], tail-off to 86.0 s); scaled to propellant * g0 * Isp.
      thrust_time_s: [0, 0.5, 3, 10, 20, 35, 50, 65, 72, 76, 80, 83, 86]
      vacuum_thrust_N: [9.222e+05, 1.061e+06, 1.103e+06, 1.088e+06, 1.014e+06, 8.761e+05,
                        7.839e+05, 6.916e+05, 5.994e+05, 4.611e+05, 2.305e+05, 7.377e+04, 0]
      ignition_delay_s: 0.8           # [TL] ignition at 115.6 s
      separation_delay_s: 0.7         # [TL] separation at 202.3 s
      top_station_m: 10.8             # [ESA] 18.3 m - 7.5 m
      length_m: 7.5                   # [ESA]
      diameter_m: 1.9                 # [ESA]
      nozzle_pivot_above_base_m: 1.0  # [EST]
      max_deflection_deg: 6.0         # [EST]
      max_deflection_rate_deg_s: 20.0 # [EST]
    - name: Z9
      kind: solid
      propellant_mass_kg: 10500.0     # [ESA]
      dry_mass_kg: 906.0              # [ESA]
      vacuum_isp_s: 295.2             # [ESA]
      nozzle_exit_area_m2: 1.35       # [EST] expansion ratio about 56
      # Shape [EST] after the published Zefiro 9 trace (peak near 314 kN [ESA], 117 s main
      # burn [ESA], tail-off to 128.0 s); scaled to propellant * g0 * Isp.
      thrust_time_s: [0, 0.5, 3, 20, 40, 60, 80, 100, 110, 116, 120, 124, 128]
      vacuum_thrust_N: [2.729e+05, 3.021e+05, 3.06e+05, 2.924e+05, 2.777e+05, 2.582e+05,
                        2.388e+05, 2.193e+05, 1.949e+05, 1.462e+05, 7.796e+04, 2.436e+04, 0]
      ignition_delay_s: 16.2          # [TL] ignition at 218.5 s
      separation_delay_s: 0.6         # [TL] separation at 347.1 s
      top_station_m: 6.9              # [ESA] 10.8 m - 3.9 m
      length_m: 3.9                   # [ESA]
      diameter_m: 1.9                 # [ESA]
      nozzle_pivot_above_base_m: 0.8  # [EST]
      max_deflection_deg: 6.0         # [EST]
      max_deflection_rate_deg_s: 20.0 # [EST]
    - name: AVUM
      kind: liquid
      propellant_mass_kg: 400.0       # [ESA] UDMH / N2O4
      dry_mass_kg: 640.0              # [ESA] about 640
      vacuum_isp_s: 315.0             # [ESA]
      nozzle_exit_area_m2: 0.05       # [EST]
      thrust_time_s: []
      vacuum_thrust_N: [2450.0]       # [ESA] 2.45 - 2.55 kN
      ignition_delay_s: 7.0           # [TL] burn 1 at 354.1 s, 7.0 s after Z9 separation
      separation_delay_s: 0.0
      top_station_m: 5.2              # [ESA] 6.9 m - 1.7 m
      length_m: 1.7                   # [ESA]
      diameter_m: 1.9                 # [ESA]
      nozzle_pivot_above_base_m: 0.3  # [EST]
      max_deflection_deg: 0.0         # the AVUM engine does not gimbal; RACS controls attitude
      max_deflection_rate_deg_s: 0.0
  fairing:
    mass_kg: 470.0                    # [RUAG]
    top_station_m: 0.0
    length_m: 7.88                    # [RUAG]
    diameter_m: 2.6                   # [RUAG]
    jettison_stage: 3                 # [TL] during the Z9 burn ...
    jettison_delay_s: 5.0             # [TL] ... at 223.5 s, 5 s after Z9 ignition
  payload:
    # The payload stack [EST]: the satellites (LARES, ALMASat-1, seven CubeSats: about 400 kg
    # [PAPER]) on their separation and support systems (the LARES System), which took about
    # 95 % of the launch capability [LARES]. 1500 kg is chosen so that this vehicle model
    # flies VV01's profile: with 400 kg a VV01-like terminal point (about 200 km) ends the Z9
    # burn near 8980 m/s, about 1.2 km/s more than the burnout from which VV01's 171 s first
    # AVUM burn builds the transfer orbit; the terminal algorithm can only spend it by lofting
    # (Z23 separating near 176 km, not 127 km). The model's stages, at their public masses and
    # vacuum Isp, outperform the real ones: 1500 kg is more than Vega lifts to 1450 km.
    mass_kg: 1500.0
    top_station_m: 2.5                # [EST] inside the fairing, above the AVUM
    length_m: 2.0                     # [EST]
    diameter_m: 1.5                   # [EST]
  aerodynamics:
    # Representative slender-body values for a 30 m x 3 m ogive-cylinder (fineness 10) [EST]:
    # C_N = C_N_alpha(M) sin(a) cos(a) + eta C_dc (A_plan / A_ref) sin^2(a) (slender-body theory
    # with the Allen-Perkins viscous crossflow term, eta = 0.65, C_dc = 1.2,
    # A_plan / A_ref = 12.7); C_N_alpha from 2.0 per rad subsonic (Munk) to 2.4 transonic;
    # C_A = C_A0(M) cos^2(a) with the power-on axial-force curve of an ogive-cylinder
    # launcher (transonic peak near Mach 1.1). The centre of pressure sits well ahead of the
    # centre of mass: the stack is aerodynamically unstable, as launchers are.
    reference_area_m2: 7.069          # pi (3.0 m)^2 / 4
    reference_length_m: 3.0
    mach: [0.0, 0.5, 0.8, 0.9, 1.0, 1.1, 1.2, 1.5, 2.0, 3.0, 4.0, 6.0, 10.0]
    alpha_deg: [0.0, 2.0, 4.0, 6.0, 8.0, 10.0, 15.0, 20.0]
    axial_force_coefficient:
      - [0.320, 0.320, 0.318, 0.316, 0.314, 0.310, 0.299, 0.283]
      - [0.320, 0.320, 0.318, 0.316, 0.314, 0.310, 0.299, 0.283]
      - [0.360, 0.360, 0.358, 0.356, 0.353, 0.349, 0.336, 0.318]
      - [0.450, 0.449, 0.448, 0.445, 0.441, 0.436, 0.420, 0.397]
      - [0.620, 0.619, 0.617, 0.613, 0.608, 0.601, 0.578, 0.547]
      - [0.720, 0.719, 0.716, 0.712, 0.706, 0.698, 0.672, 0.636]
      - [0.700, 0.699, 0.697, 0.692, 0.686, 0.679, 0.653, 0.618]
      - [0.620, 0.619, 0.617, 0.613, 0.608, 0.601, 0.578, 0.547]
      - [0.520, 0.519, 0.517, 0.514, 0.510, 0.504, 0.485, 0.459]
      - [0.400, 0.400, 0.398, 0.396, 0.392, 0.388, 0.373, 0.353]
      - [0.330, 0.330, 0.328, 0.326, 0.324, 0.320, 0.308, 0.291]
      - [0.270, 0.270, 0.268, 0.267, 0.265, 0.262, 0.252, 0.238]
      - [0.230, 0.230, 0.229, 0.227, 0.226, 0.223, 0.215, 0.203]
    normal_force_coefficient:
      - [0.000, 0.080, 0.174, 0.284, 0.408, 0.546, 0.947, 1.422]
      - [0.000, 0.080, 0.174, 0.284, 0.408, 0.546, 0.947, 1.422]
      - [0.000, 0.080, 0.174, 0.284, 0.408, 0.546, 0.947, 1.422]
      - [0.000, 0.083, 0.181, 0.294, 0.421, 0.563, 0.968, 1.442]
      - [0.000, 0.090, 0.195, 0.315, 0.449, 0.597, 1.011, 1.482]
      - [0.000, 0.094, 0.202, 0.325, 0.463, 0.614, 1.033, 1.502]
      - [0.000, 0.097, 0.209, 0.336, 0.476, 0.631, 1.054, 1.522]
      - [0.000, 0.090, 0.195, 0.315, 0.449, 0.597, 1.011, 1.482]
      - [0.000, 0.087, 0.188, 0.305, 0.435, 0.580, 0.990, 1.462]
      - [0.000, 0.083, 0.181, 0.294, 0.421, 0.563, 0.968, 1.442]
      - [0.000, 0.080, 0.174, 0.284, 0.408, 0.546, 0.947, 1.422]
      - [0.000, 0.080, 0.174, 0.284, 0.408, 0.546, 0.947, 1.422]
      - [0.000, 0.080, 0.174, 0.284, 0.408, 0.546, 0.947, 1.422]
    # Nose lift near the fairing's forward half, moving aft with Mach as body lift grows [EST].
    center_of_pressure_station_m: [6.0, 6.0, 6.2, 6.5, 7.0, 7.5, 7.8, 8.2, 8.8, 9.5, 10.0,
                                   10.5, 11.0]
    pitch_damping_coefficient: -50.0  # [EST] slender-body order of magnitude, per rad, on D
    ceiling_m: 150000.0

environment:
  gravity_zonal_degree: 4             # the truth's gravity: J2, J3 and J4 (EGM96 values)
  wind:
    # Design wind [EST]: a representative equatorial profile, easterly trade winds at the
    # surface and an upper-tropospheric easterly jet near 12-14 km; not a measured profile.
    altitude_m: [0, 1000, 3000, 6000, 9000, 12000, 14000, 17000, 20000, 25000, 30000, 40000,
                 60000]
    speed_m_s: [5, 8, 10, 13, 18, 25, 27, 20, 12, 10, 12, 20, 30]
    direction_from_deg: [90, 90, 90, 90, 90, 90, 90, 90, 90, 90, 90, 90, 90]
    gusts:
      # A design 1-cosine gust met near maximum dynamic pressure [EST]: 9 m/s peak
      # (the MIL-HDBK-1797 discrete-gust order of magnitude), across the flight path.
      - start_altitude_m: 11500.0
        length_m: 600.0
        amplitude_m_s: 9.0
        direction_from_deg: 0.0
    turbulence:
      enabled: false
      sigma_m_s: 2.0                  # [EST] light-to-moderate (MIL-F-8785C)
      length_m: 533.0                 # MIL-F-8785C high-altitude scale length (1750 ft)
      top_m: 20000.0

dispersions:
  # One-sigma values [EST], used only when enabled (the Monte Carlo campaigns).
  enabled: false
  thrust_magnitude_sigma: 0.01        # 1 % thrust level per solid motor
  isp_sigma: 0.003                    # 0.3 % specific impulse per solid motor (its impulse)
  liquid_thrust_sigma: 0.01           # 1 % thrust level of the AVUM engine
  liquid_isp_sigma: 0.003             # 0.3 % AVUM specific impulse
  dry_mass_sigma: 0.005               # 0.5 % of each stage's inert mass
  propellant_mass_sigma: 0.002        # 0.2 % propellant loading
  thrust_misalignment_sigma_deg: 0.05
  thrust_offset_sigma_m: 0.003
  cg_offset_sigma_m: 0.005
  density_sigma: 0.05
  density_correlation_length_m: 5000.0
  wind_speed_sigma: 0.2

open_loop:
  # The open-loop programme of the kinematic mode: vertical rise, pitch-over, gravity turn.
  vertical_rise_s: 3.0
  pitch_over_duration_s: 16.0
  pitch_over_angle_deg: 20.0          # [EST] chosen so that P80 separates near 60 km [TL]
  upper_stage_burns_s:                # [TL] AVUM burn 1 354.1 s to 525 s, burn 2 at 2887 s
    - [354.1, 170.9]
    - [2887.0, 304.0]                 # [EST] duration: the closed-loop plan's circularisation

guidance:
  # The terminal algorithm steers stages 2-3 to the 3rd stage's terminal point [EST]: burnout
  # at 222 km, climbing at 2 deg, on a sub-orbital path (about 7950 m/s inertial; Z9 cannot be
  # shut down). The AVUM's first burn, 7 s after separation plus the turn to its attitude,
  # builds the transfer orbit from it, as VV01's did [TL] (354.1 s to 525 s), and absorbs a
  # stage's excess or missing impulse; the climb puts the transfer orbit's perigee before
  # burn 1, so that its apoapsis, where burn 2 circularises, comes near 2887 s [TL] (horizontal
  # burnout would put it about 500 s later). The altitude sets Z23's separation (127 km [TL]:
  # 135 km here; lower raises the burnout speed and shortens burn 1), the flight-path angle
  # burn 2's time (about 220 s earlier per degree).
  algorithm: terminal
  terminal_altitude_km: 222.0
  terminal_flight_path_angle_deg: 2.0
  major_cycle_s: 1.0
  freeze_before_burnout_s: 8.0
  tracking_position_gain_per_s2: 0.004
  tracking_velocity_gain_per_s: 0.1
  onboard_gravity_zonal_degree: 2     # the onboard model: central field + J2
  max_command_rate_deg_s: 5.0         # command shaping: the commanded attitude turns slower

autopilot:
  # [EST] rigid-body design: attitude-loop natural frequency per solid stage, well below the
  # TVC servo's bandwidth (time constant 0.03 s) and the 50 Hz sampling.
  tvc_natural_frequency_rad_s: [2.0, 2.5, 2.5]
  tvc_damping: 0.7
  racs_natural_frequency_rad_s: 0.6
  racs_damping: 0.8
  racs_max_torque_N_m: 300.0          # [EST] cold-gas RACS of the AVUM
  racs_max_rate_deg_s: 3.0
  tvc_time_constant_s: 0.03           # [EST]

# The inertial systems of the seed paper's section III: the onboard software's settings and the
# grades of both units (whichever "navigation" flies). The strapdown unit's are a published data
# sheet (the terms it leaves out [EST]); the platform's are [EST], the class the paper's GSP
# describes (lvnav/models/grades.py gives the reasoning of each value).
ins:
  errors_enabled: true              # false: error-free sensors, the algorithms' own error
  onboard_model: onboard            # "truth": the navigators use the truth's gravity field
  onboard_gravity_zonal_degree: 2   # the onboard model's J2 (the truth flies J2..J4)
  alignment_time_s: 300.0           # SINS gyrocompassing on the pad, ending at the run's start
  pad_vertical_aiding: true         # the pad's altitude holds the vertical channel to lift-off
  # The strapdown unit's data sheet (lvnav/models/grades.py STRAPDOWN_UNITS): "hg9900", the
  # Honeywell HG9900 navigation-grade ring-laser IMU's published figures (gyro bias 0.0035 deg/h,
  # ARW 0.002 deg/sqrt(h), accelerometer bias 25 ug), the class launchers fly; or "tactical"
  # (1 deg/h gyros, 100 ug accelerometers). A strapdown_accelerometer or strapdown_gyro block
  # here overrides the unit's fields one by one.
  strapdown_unit: hg9900
  platform:                         # gyro-stabilized platform and its integrating accelerometers
    alignment_azimuth_sigma_arcsec: 120.0
    alignment_horizon_sigma_arcsec: 60.0
    alignment_vertical_sigma_arcsec: 60.0
    free_drift_expected_deg_h: [0.3, -0.2, 0.25]
    free_drift_sigma_deg_h: 1.0
    acceleration_drift_expected_deg_h_per_g: [0.5, 0.5, 0.5]
    acceleration_drift_sigma_deg_h_per_g: 1.0
    unbalance_drift_expected_deg_h_per_g: [1.0, 1.0, 1.0]
    unbalance_drift_sigma_deg_h_per_g: 2.5
    rigidity_drift_expected_deg_h_per_g2: [0.0, 0.0, 0.0]
    rigidity_drift_sigma_deg_h_per_g2: 0.1
    accelerometer_misalignment_sigma_arcsec: 60.0
    accelerometer_scale_factor_ppm: 300.0
    accelerometer_bias_ug: 100.0
    accelerometer_vrw_m_s_per_sqrt_h: 0.01
    deadband_m_s: 1.0e-5
    gimbal_angle_bias_sigma_arcsec: 20.0
    gimbal_angle_noise_arcsec: 10.0

# The GPS constellation and the receiver (the paper's problems 5 and 6). No navigation file
# covers 13 February 2012 in the repository: the nominal 24-slot constellation, referenced to
# the lift-off epoch, stands in for the day's constellation (a RINEX navigation file or a
# YUMA/SEM almanac of the day goes in ephemeris_file). INS-only flights carry the receiver for
# its visibility and its own solution; an integration scheme (below) flies on it.
gps:
  enabled: true
  ephemeris_file: ""
  exclude_prns: []
  ephemeris_errors_enabled: true    # per-run RTN orbit errors (0.5, 1.5, 1.0 m) and 2.5 ns clock
  receiver_clock: tcxo              # [EST] a TCXO, as a small launcher's receiver carries
  channels: 12                      # the paper's Table 1 lists 5 to 10; 12 is common today
  antenna_boresight_B: [1.0, 0.0, 0.0]  # [EST] on the fairing's nose cone, along X_B
  antenna_mask_deg: 0.0             # the hemisphere in front of the antenna
  elevation_mask_deg: 5.0           # near the ground ...
  elevation_mask_max_height_m: 10000.0  # ... below 10 km
  grazing_height_m: 100000.0        # lines of sight pass above the atmosphere's 100 km
  solution: kf                      # the receiver's own filter (the loose scheme's first)
  faults: []                        # scripted outages, satellite limits, pseudorange steps

# What the onboard filters assume (lvnav/navigation/filter_config.py), configured apart from
# the truth's sensor and GPS error settings above: the integration filter of the scheme named
# by "integration" and the receiver's own PVT filter. An empty value ("" or null) takes the
# data sheet that the scenario names for the unit: the grades in "ins", the oscillator of
# "gps.receiver_clock" (never the truth's error-free grades of ins.errors_enabled: false).
filter:
  oscillator: ""                    # the receiver's (Brown and Hwang, Table 9.1: TCXO, OCXO)
  bias_model: random_constant       # IMU bias states: random constants ("gauss_markov")
  sigma_p0_m: 10.0                  # [EST] the pad's surveyed position, per axis
  sigma_v0_m_s: 0.1                 # [EST] at rest on the pad, per axis
  gate_probability: 0.9999          # chi-square gate of every update
  covariance_period_s: 0.1          # the covariance's time update at 10 Hz
  sigma_clock0_m: 3.0e+4            # tight: the receiver clock at switch-on (0.1 ms)
  sigma_clock_drift0_m_s: 30.0      # ... and its drift (1e-7 s/s)
  ure_sigma_m: 0.5                  # tight: [EST] white range error beside the thermal noise
  rate_sigma_floor_m_s: 0.02        # tight: [EST] the same for the rates
  correct_atmosphere: true          # tight: the broadcast ionosphere and troposphere models
  loose_r_factor: 1.0               # loose: R of a fix = factor times its covariance
  aggressive_r_factor: null         # loose_aggressive: null, the covariance steps per epoch
  default_fix_sigma_m: 10.0         # a fix without covariance: per axis ...
  default_fix_sigma_m_s: 0.5        # ... and in velocity
  range_bias_channels: 12           # tight: one signal-in-space bias state per channel
  sis_sigma_m: 1.0                  # ... the published SISRE of GPS, about 1 m
  sis_time_s: .inf                  # ... random constants over the flight
  iono_scale_sigma: 0.5             # tight: Klobuchar removes about half of the delay
  elevation_mask_deg: 0.0           # tight: no ray below the local horizontal, where the
                                    # broadcast ionosphere model says nothing (from altitude
                                    # those rays graze the F layer)
  # The tight filter's margins for what its models do not follow (tuned on seeds 1001-1008,
  # never the acceptance seeds 1-50; README "The truth and what the filters do not know"):
  iono_scale_height_m: 70000.0      # tight: k_I decorrelates over one Chapman scale height
                                    # of climb (the onboard height factor's own 70 km): the
                                    # ratio of the real delay to the model's changes as the
                                    # vehicle climbs through the F layer
  iono_ray_sigma: 0.3               # tight: [EST] each ray's share of Klobuchar's error beside
                                    # the common k_I (about 50 % rms in all, Klobuchar 1987),
                                    # times the modelled slant delay ...
  iono_ray_states: true             # ... as one state per channel, not white: the ray's error
                                    # is as slow as the layer it crosses; white in R, the filter
                                    # averaged it away (tuning seeds 1001-1008, VV01 real sky,
                                    # dispersions on: position NEES 15.6 -> 5.3, inside 3 -> 50 %)
  iono_rate_sigma: 1.0              # tight: the modelled ionospheric rate is the slope of a
                                    # one-layer Chapman profile: as uncertain as itself
  tropo_scale_sigma: 0.05           # tight: k_T, the troposphere model's error common to all
                                    # rays: DO-229's 0.12 m zenith over its 2.4 m at sea level
  tropo_model_sigma: 0.05           # tight: ... and each ray's own share (DO-229's sigma
                                    # 0.12 m times the mapping function), white
  tropo_rate_sigma: 0.2             # tight: [EST] the modelled tropospheric rate (the slope of
                                    # two exponential profiles) to 20 %
  multipath_zenith_sigma_m: 0.13    # tight: the airframe's multipath, DO-229's airborne model
  multipath_horizon_sigma_m: 0.53   # ... 0.13 + 0.53 exp(-el / 10 deg) m, white (its ~30 s
  multipath_elevation_scale_deg: 10.0  # correlation is left to the range-bias states)
  tropo_mask_deg: 5.0               # tight: no ray below 5 deg while in the troposphere, where
  tropo_mask_height_m: 40000.0      # the mapping functions part (the usual 5 deg cut-off);
                                    # above 37 km the model's delay is under 1 % of the ground's
  fix_bias_sigma_m: null            # loose: the fix-error states' level from each fix
  fix_bias_time_s: 400.0            # ... their correlation time, and the white share of the
  fix_white_fraction: 0.37          # fix's variance: the fit on VV01 ascents, seeds 101-130
  g_sensitivity_sigma: null         # SINS: the gyro data sheet's g-sensitivity
  accel_gain_time_s: 5.0            # [EST] the accelerometers' gain errors (process noise, no
                                    # states) as one constant error over 5 s while the bias
                                    # states learn f x SF; the GPS period (1 s) left the
                                    # velocity NEES 2-3 per dof under thrust (seeds 1001-1008)
  gain_bias_kick: true              # SINS: the bias states hold f x SF of the last thrust: their
                                    # variance grows by (sigma_gain |df|)^2 when the specific
                                    # force changes by df (burnout, ignition)
  drift_rate_psd: null              # GSP: from the platform's data sheet
  strapdown_accelerometer: null     # the grades the filter assumes: those named in "ins"
  strapdown_gyro: null
  platform: null
  sigma_scale: 1.0                  # the mismatch study: every sensor error sigma the filter
                                    # assumes told k times the design's (pad priors unchanged)
  receiver:                         # the receiver's own PVT filter
    acceleration_psd_m2_s3: 100.0   # [EST] white acceleration: thrust and gravity unmodelled
    ure_sigma_m: 0.5                # [EST] white range error on the pad (multipath) ...
    ure_fade_height_m: 300.0        # ... fading with the height above the pad
    rate_sigma_floor_m_s: 0.02      # [EST]
    iono_model_sigma: 0.5           # Klobuchar removes about half of the delay
    tropo_model_sigma: 0.05         # the troposphere model's relative error
    range_bias_channels: 12         # one signal-in-space bias state per channel
    sis_sigma_m: 0.93               # the SISRE of the published broadcast accuracy
    consider_range_errors: true     # Schmidt-Kalman: the range errors considered, not estimated
    multipath_zenith_sigma_m: 0.13  # the airframe's multipath, which does not fade (DO-229's
    multipath_horizon_sigma_m: 0.53 # airborne model 0.13 + 0.53 exp(-el / 10 deg) m), white
    multipath_elevation_scale_deg: 10.0
    iono_rate_sigma: 1.0            # the modelled delays' rates, as the tight filter's: the
    tropo_rate_sigma: 0.2           # slopes of the height profiles (loose A, seeds 1001-1008)
    gate_probability: 0.9999        # chi-square gate of each satellite and each epoch, with
                                    # fault exclusion (RAIM) when 6 or more are in view
  health:                           # every onboard filter's watch over its own health
    min_aided_fraction: 0.5         # warn when a filter had GPS for less of the flight
    nis_window_epochs: 10           # the NIS test's sliding window, epochs
    nis_probability: 0.999          # ... against its two-sided chi-square bounds
    max_position_sigma_m: 10000.0   # covariance ceilings per axis: beyond, the filter no
    max_velocity_sigma_m_s: 100.0   # longer knows where it is
    divergence_epochs: 5            # epochs in a row with every measurement rejected
    divergence_nis_factor: 10.0     # ... or with a NIS beyond 10 times its bound
    nis_low_alarm: false            # the low bound too (the receiver is pessimistic on the pad)

rates:
  onboard_clock_hz: 100.0
  guidance_hz: 10.0
  autopilot_hz: 50.0
  imu_hz: 100.0
  platform_hz: 50.0
  platform_navigation_hz: 1.0
  strapdown_navigation_hz: 100.0
  gps_hz: 1.0

simulation:
  plant_mode: six_dof                 # closed loop; "kinematic" flies the open-loop programme
  end_time_s: 3600.0                  # past the AVUM's circularisation burn
  # The truth in fixed runge_kutta3 steps of the IMU period: every onboard event is on a step
  # boundary, and the truth at Z9 separation is within 1.4 mm and 0.03 mm/s of runge_kutta5
  # error-controlled to 1e-10 (tests/flight/test_integrator_convergence.py).
  integrator: runge_kutta3
  fixed_step: true
  max_step_s: 0.01
  accuracy: 1.0e-7                    # (used only with fixed_step: false)
  log_period_s: 0.5
