# TR-238's own engine, the JR100H lift jet (pipeline.turbojet), tested by TR-238's four methods
# with its settings and instruments, with a report of its six findings. The settings: ±500 rpm
# steps at 9 500 … 12 500 rpm, ±200 rpm sines at the report's 20 frequencies (0.01 … 12.8 Hz),
# ±100 rpm binary noise with Table 7's constants, read through the speed converter (0.044 s) and
# thermocouples (1.14 … 0.70 s) and corrected as TR-238 corrected them. The run folder gains
# report.md/.html and findings.json: findings 1–6 with verdicts, beside four negative controls.
# The 0.01 Hz sines make it long (≈ 4 min of CPU, the controls included; docs/turbojet.md).
experiment: engine
name: tr238-jr100h
plant:
  model: jr100h
  fuel_dead_time_s: 0.01
  instruments: true
  noise_scale: 1.0
operating_speeds: [9500, 10000, 10500, 11000, 11500, 12000, 12500]
sim_rate_hz: 1000
sample_rate_hz: 100
band_scale: 1.0
seed: 238
step: {speed_amplitude: 500, hold_s: 8.0, pre_s: 1.0}
sine: {speed_amplitude: 200, cycles: 3, settle_time_constants: 8}
random: {speed_amplitude: 100}
linearity: {enabled: false}
analysis: {structure_test: true, dead_time_from: random_speed}
report:
  findings: tr238
  controls: [jr100h_linear, jr100h_frozen, no_dead_time, combustor_lag]
