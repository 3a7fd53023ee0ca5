# TR-89 case 300 m, record b: a 15 s record analysed as in the report.
# Flight: 300 m above sea level Tama hills, terrain 90 m, so 210 m above ground;
# TAS 76 m/s, 2750 rpm (TR-89 section 2). Turbulence: von Karman; L_w from the
# MIL-F-8785C law at 210 m above ground (210 m; scale_length_m omitted on purpose).
# sigma_w is the process sigma whose expected measured sigma on a 15 s record after the 2nd-order
# 0.1 Hz high-pass is 0.645 m/s, TR-89 Table 3: 0.68 (time above), 0.61 (crossings)
# (fraction sqrt(E[s^2])/sigma_w = 0.714; docs/tr89.md, pipeline.experiments.study.calibrated_sigma_w_mps).
# Seed rule: 100 x height + record number (fixed before any run). Airframe-fidelity elements on.
name: tr89-300m-b
aircraft: queenair_b65
flight:
  altitude_m: 300
  tas_mps: 76.0
  engine_rpm: 2750
  ground_elevation_m: 90
duration_s: 15.0
settle_s: 5.0
sample_rate_hz: 100
sim_rate_hz: 200
seed: 30002
atmosphere:
  turbulence:
    model: von_karman
    sigma_w_mps: 0.903
    spanwise_strips: 8
airframe:
  penetration: true
  unsteady_lift: true
  bending_mode: true
  bending_frequency_hz: 6.5
  bending_damping_ratio: auto  # structural 0.005 + the model's aerodynamic damping at this flight condition
# TR-89 instruments (docs/instruments.md; the preset's vane is damped flat to 10 Hz, zeta 0.65).
instruments: {preset: tr89}
analysis:
  reconstruction: eq1
  spectral: {lags: 100, window: W2, confidence: 0.95, shift: auto}
  slope_band_hz: [0.5, 10.0]
  slope_method: whittle
  counting: {level_width_mps: 0.5, deadband_mps: 0.0}
  error_budget: {enabled: true, effects: false}
outputs: {figures: true, recording: true}
