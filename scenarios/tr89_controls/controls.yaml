# Negative controls of the TR-89 study (docs/tr89.md, "Negative controls").
#
# Each control is the eight cases of scenarios/tr89/ with one input changed so that a specific
# TR-89 finding must come out "not reproduced". If it does not, the finding's criteria cannot
# fail and its verdict in the main study means nothing. Run them with the main study:
#
#     gustpipe study scenarios/tr89/ --controls scenarios/tr89_controls/
#
# Each control's scenarios are written to <study>/controls/<name>/scenarios/ and run as a study
# there; the main report lists every control's verdicts. The top-level `override` is merged into
# every case of every control, a control's `override` into its every case, its `by_case` into
# the case of that name (in that order).
name: tr89-controls
controls_of: ../tr89
# the verdicts use neither the recordings nor the error budget; per-run figures stay
override:
  outputs: {recording: false}
  analysis: {error_budget: {enabled: false}}
controls:
  - name: dryden
    must_fail: [1]
    changes: Dryden turbulence (spectrum falls as f^-2) instead of von Karman (f^-5/3)
    override:
      atmosphere: {turbulence: {model: dryden}}

  - name: rigid-wing
    must_fail: [2]
    changes: no wing bending mode
    override:
      airframe: {bending_mode: false}

  - name: height-dependent-airframe
    must_fail: [3]
    changes: >-
      the airplane's response changes with height: true airspeed 56, 64, 72, 80 m/s at 180, 300,
      580, 1520 m instead of 74, 76, 75, 79 m/s (the gust response scales with airspeed)
    by_case:
      tr89-180m-a: {flight: {tas_mps: 56.0}}
      tr89-180m-b: {flight: {tas_mps: 56.0}}
      tr89-300m-a: {flight: {tas_mps: 64.0}}
      tr89-300m-b: {flight: {tas_mps: 64.0}}
      tr89-580m-a: {flight: {tas_mps: 72.0}}
      tr89-580m-b: {flight: {tas_mps: 72.0}}
      tr89-1520m-a: {flight: {tas_mps: 80.0}}
      tr89-1520m-b: {flight: {tas_mps: 80.0}}

  - name: uniform-span
    must_fail: [4]
    changes: a 1-D gust field, uniform over the span (spanwise_strips 1 instead of 8)
    override:
      atmosphere: {turbulence: {spanwise_strips: 1}}

  - name: intermittent
    must_fail: [5]
    changes: >-
      strongly intermittent turbulence: 150 m patches whose sigma is lognormal with a spread of
      1.0 in ln sigma (a 15 s record crosses about 7 patches)
    override:
      atmosphere: {turbulence: {patchy: {patch_length_m: 150.0, sigma_log_spread: 1.0}}}

  - name: narrow-band
    must_fail: [6, 7]
    changes: >-
      a narrow-band gust record: the instruments band-pass 2-3 Hz (4th-order high-pass at 2 Hz,
      8th-order low-pass at 3 Hz) instead of 0.1-20 Hz; the meter's levels are about 0.5 sigma
      of the narrow-band record (0.06, 0.07, 0.08, 0.09 m/s), as TR-89's were of its record
    override:
      instruments: {highpass_corner_hz: 2.0, highpass_order: 4, lowpass_corner_hz: 3.0, lowpass_order: 8}
    by_case:
      tr89-180m-a: {analysis: {counting: {level_width_mps: 0.06}}}
      tr89-180m-b: {analysis: {counting: {level_width_mps: 0.06}}}
      tr89-300m-a: {analysis: {counting: {level_width_mps: 0.07}}}
      tr89-300m-b: {analysis: {counting: {level_width_mps: 0.07}}}
      tr89-580m-a: {analysis: {counting: {level_width_mps: 0.08}}}
      tr89-580m-b: {analysis: {counting: {level_width_mps: 0.08}}}
      tr89-1520m-a: {analysis: {counting: {level_width_mps: 0.09}}}
      tr89-1520m-b: {analysis: {counting: {level_width_mps: 0.09}}}
