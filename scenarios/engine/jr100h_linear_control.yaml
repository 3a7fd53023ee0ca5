# Negative control of TR-238's finding 3: the JR100H linearised at each operating point
# (pipeline.turbojet.linear_plant), tested by the same ±500 rpm steps and instruments as
# jr100h_test_cell.yaml. A linear engine accelerates and decelerates with one T_E, so its
# report must find finding 3 "not reproduced"; the real engine's steps differ by ≈ 7 %.
experiment: engine
name: tr238-jr100h-linear-control
plant:
  model: jr100h_linear
operating_speeds: [9500, 11000, 12500]
sim_rate_hz: 1000
sample_rate_hz: 100
band_scale: 1.0
seed: 238
methods: [static, step]
step: {speed_amplitude: 500, hold_s: 8.0, pre_s: 1.0}
linearity: {enabled: false}
report: {findings: tr238}
