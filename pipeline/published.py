"""Numbers the reports published (TR-89, TR-238), which the experiments compare against and the
writers print.

Kept apart from the experiments so that a writer (:mod:`pipeline.outputs.report`) can label a
table with them without importing an experiment.
"""

from __future__ import annotations

#: TR-89 Table 3: σ [m/s] estimated from each distribution, by height row (the 1520 m flight is
#: printed as 1500).
TR89_TABLE3_MPS: dict[int, dict[str, float]] = {
    180: {"time_above": 0.58, "level_crossing": 0.59, "maxima": 0.63, "minima": 0.53,
          "zero_crossing_extremes": 0.72, "amplitude": 0.53},
    300: {"time_above": 0.68, "level_crossing": 0.61, "maxima": 0.63, "minima": 0.58,
          "zero_crossing_extremes": 0.61, "amplitude": 0.57},
    580: {"time_above": 0.68, "level_crossing": 0.67, "maxima": 0.64, "minima": 0.67,
          "zero_crossing_extremes": 0.56, "amplitude": 0.55},
    1500: {"time_above": 1.02, "level_crossing": 1.08, "maxima": 1.10, "minima": 1.05,
           "zero_crossing_extremes": 0.89, "amplitude": 0.73},
}  # fmt: skip
#: Table 3's columns in its order, with its headings.
TABLE3_DISTRIBUTIONS: dict[str, str] = {
    "time_above": "time above level (I)",
    "level_crossing": "level crossing",
    "maxima": "maxima",
    "minima": "minima",
    "zero_crossing_extremes": "zero-crossing max",
    "amplitude": "amplitude",
}
#: TR-89 finding 1: slopes of the eight cases and their mean.
TR89_SLOPE_RANGE = (-1.8, -1.6)
TR89_SLOPE_MEAN = -1.7

# ---- NAL TR-238 (1971): the JR100H lift jet's dynamic characteristics -------------------------
# Only what the OCR'd text states in numbers is here; TR-238's measured and computed T_E, K_E
# and leads against speed were plotted (Figs. 31–36) and are lost with the figures: the seed
# keeps their captions only (see TR238_LOST).

#: Dead time of speed and thrust, fuel line plus combustion [s]: §7 (1)–(2), read off the
#: random-signal correlations (Figs. 21–24).
TR238_DEAD_TIME_S = 0.01
#: Speed pickup (60-pulse train through a D/A converter): first-order lag [s], §5.1 and §6
#: ("about 0.044 s, corner 3.64 c/s"; measured).
TR238_SPEED_PICKUP_LAG_S = 0.044
#: Thermocouple (sheathed CA) time constants chosen by the correction [s] by speed [rpm], §6.
TR238_THERMOCOUPLE_LAG_S: dict[int, float] = {9500: 1.14, 10500: 0.75, 11500: 0.70}
#: The test signals as TR-238 states them (Tables 4–6): speed changes [rpm] and steady speeds.
TR238_TEST_SIGNALS = {
    "step": {"speed_change_rpm": 500.0, "speeds_rpm": (9500, 10000, 10500, 11000, 11500, 12000, 12500), "source": "Table 4"},
    "sine": {"speed_amplitude_rpm": 200.0, "speeds_rpm": (9500, 10500, 11500, 12500), "source": "Table 5 (20 frequencies 0.01 … 12.8 c/s)"},
    "random": {"speed_amplitude_rpm": 100.0, "speeds_rpm": (9500, 10500, 11500, 12500), "source": "Table 6 (binary noise, band 1 kc/s)"},
}  # fmt: skip
#: TR-238's JR100H constants (Table 3).
TR238_TABLE3 = {
    "rotor_inertia_kgms2": 0.1375,
    "fuel_heating_value_kcalpkg": 10500.0,
    "jet_nozzle_area_m2": 0.133,
    "turbine_nozzle_area_m2": 0.0595,
}
#: What TR-238 shows only in figures the seed lost: the quantity, its figure, what the text says.
TR238_LOST = {
    "time_constant_s": ("Fig. 31", "T_E against speed: computed, transient (acceleration and deceleration apart), frequency response, random signal; falls with speed"),
    "speed_gain": ("Fig. 36", "K_E against speed, from the static fuel–speed curve; falls with speed"),
    "thrust_lead": ("Fig. 32", "a against speed; computed slightly above measured; acceleration below deceleration"),
    "t4_lead": ("Fig. 33", "b against speed, computed only (T4 was not measured: risk to the engine); > 1 at low speed, → 1 at high"),
    "t5_lead": ("Fig. 34", "c against speed; very large overshoot at low speed, none at high"),
    "p3_lead": ("Fig. 35", "d against speed (scattered)"),
    "table1": ("Table 1", "thrust, sfc, airflow, pressure ratio, design speed, bleed: row labels only"),
}  # fmt: skip
#: TR-238's findings as the issue numbers them, each with where TR-238 states it.
TR238_FINDINGS: dict[int, tuple[str, str]] = {
    1: ("Speed is a first-order lag; thrust, compressor outlet pressure and turbine outlet "
        "temperature are lead–lag with the same lag.", "§3 eqs. 3.5–3.20; §6, Figs. 17–20, 25–28"),
    2: ("T_E and K_E fall as the speed rises (compressor work grows faster with speed than "
        "turbine power).", "§4, Figs. 31, 36"),
    3: ("Frequency-response and random-signal T_E agree; the transient (±500 rpm steps) gives "
        "lower values and differs between acceleration and deceleration (the operating path on "
        "the compressor map differs); the prediction lies between.", "§7 (1), Figs. 31, 37"),
    4: ("The thrust lead a is predicted slightly above the measured one, with the same trend; "
        "a is lower for acceleration steps than for deceleration.", "§7 (2), Fig. 32, App. 3"),
    5: ("Turbine temperature leads b, c > 1 at low speed (large overshoot), → 1 at high "
        "speed.", "§7 (3)–(4), Figs. 33, 34, 38"),
    6: ("Dead time ≈ 0.01 s (fuel line and combustion).", "§7 (1)–(2), Figs. 21–24"),
}  # fmt: skip
