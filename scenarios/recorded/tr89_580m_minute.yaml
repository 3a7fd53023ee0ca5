# A minute of SIMULATED TR-89 flight data at 100 Hz, analysed as a recorded flight.
# The data file tr89_580m_minute.csv is not a flight record: `gustpipe export` wrote it from a
# simulated run of scenarios/tr89/580m_a.yaml lengthened to 55 s (5 s of settling before it,
# so the tape holds 60 s from t = -5 s), JSBSim Queen Air through von Karman turbulence, TR-89
# instrument preset, in degrees, g and knots. The airspeed column is the run's constant 75 m/s
# (the simulated instruments have no airspeed sensor). Copy this folder out with
# `gustpipe scenarios copy recorded DIR` and replace the file and the column names with yours
# (docs/recorded.md).
experiment: recorded
name: recorded-tr89-580m-minute
description: A minute of simulated TR-89 data (580 m, record a) read as a recorded flight, deg/g/kt.
data:
  file: tr89_580m_minute.csv
  time:
    column: time_s
    unit: s
  channels:
    alpha_vane:
      column: alpha_vane_deg
      unit: deg
    pitch_rate:
      column: pitch_rate_degps
      unit: deg/s
    accel_up:
      column: accel_up_g
      unit: g
      sign: 1
      senses_gravity: true
      zero: none
    tas:
      column: tas_kt
      unit: kt
  segment_s:
  - 0.0
  - 55.0
geometry:
  vane_arm_m: 4.46
  vane_to_wing_m: 4.63
  vane_upwash_factor: 0.1
drift_highpass:
  order: 2
  corner_hz: 0.1
analysis:
  reconstruction: eq1
  reconstruction_correction: none
  spectral:
    lags: 100
    window: W2
    confidence: 0.95
    shift: auto
    prewhiten: auto
    figure_band_hz: null
  slope_band_hz:
  - 0.5
  - 10.0
  slope_method: whittle
  counting:
    level_width_mps: 0.5
    deadband_mps: 0.0
    deadband_position: centred
    n_levels: 11
  error_budget:
    enabled: false
    effects: null
outputs:
  figures: true
  recording: true
