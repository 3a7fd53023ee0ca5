"""The fits' stated standard errors against their actual scatter (seeded Monte Carlo).

A known model plus white measurement noise, identified by the step (time-domain), sine and
random-signal methods over many seeds: the standardised errors (estimate − truth)/σ must have a
standard deviation near 1. With N seeds the sample standard deviation of N standard normal values
has a standard error 1/√(2N); the band allows 3.5 of them around 1, widened on the low side for
the random-signal method, whose correlated spectral points make its errors slightly
conservative (measured: 0.85–0.95 over 60 seeds). benchmarks/tr238_uncertainty.py does the same on
the JR100H test cell (docs/turbojet.md, Uncertainty).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from pipeline.analysis import identify
from pipeline.experiments.engine import prbs_signal

TRUE = identify.TransferModel(
    gain=8000.0,
    time_constant_s=0.5,
    second_time_constant_s=0.044,
    dead_time_s=0.01,
    structure="lag2",
)
NOISE = 2.0  # rpm: the JR100H speed converter's assumed noise
SEEDS = 24


def _band(z) -> None:
    z = np.asarray(z, dtype=float)
    se = 1.0 / math.sqrt(2 * z.size)
    assert 1.0 - 3.5 * se - 0.1 <= np.std(z) <= 1.0 + 3.5 * se, np.round(z, 2)
    # the mean of N standardised errors has standard error 1/√N
    assert abs(np.mean(z)) <= 3.5 / math.sqrt(z.size), np.round(z, 2)


def test_step_fit_standard_errors_match_the_scatter():
    dt = 0.01
    u = np.concatenate([np.zeros(100), np.full(500, 0.0625)])
    z = {"time_constant_s": [], "gain": []}
    for seed in range(SEEDS):
        y = identify.simulate(TRUE, u, dt) + np.random.default_rng(seed).normal(0, NOISE, u.size)
        fit = identify.fit_time_response(
            u, y, dt, "lag2", fixed={"second_time_constant_s": 0.044}, max_dead_time_s=0.1
        )
        for key in z:
            z[key].append((getattr(fit.model, key) - getattr(TRUE, key)) / fit.standard_errors[key])
    for values in z.values():
        _band(values)


def test_sine_fit_standard_errors_match_the_scatter():
    dt = 0.01
    frequencies = (0.1, 0.2, 0.4, 0.8, 1.6, 3.2, 6.4, 12.8)
    z = []
    for seed in range(SEEDS):
        rng = np.random.default_rng(seed)
        records = []
        for f_hz in frequencies:
            settle = int(round(8 * TRUE.time_constant_s / dt))  # the experiment's default
            n = settle + int(round(2 / (f_hz * dt)))
            u = 0.025 * np.sin(2 * np.pi * f_hz * np.arange(n) * dt)
            # the plant holds each value over its step (as the engine experiment's plants do)
            y = identify.simulate(TRUE, u, dt, "zoh") + rng.normal(0, NOISE, n)
            records.append((u[settle:], y[settle:], f_hz))
        response = identify.sine_response(records, dt, input_hold_s=dt)
        fit = identify.fit_frequency_response(
            response.f_hz,
            response.response,
            "lag2",
            weights=1.0 / response.rel_se,
            fixed={"second_time_constant_s": 0.044},
            max_dead_time_s=0.1,
        )
        z.append((fit.model.time_constant_s - 0.5) / fit.standard_errors["time_constant_s"])
    _band(z)


def test_random_signal_standard_errors_match_the_scatter():
    dt = 0.04  # TR-238 Table 7's slow row
    z = {"time_constant_s": [], "dead_time_s": []}
    for seed in range(SEEDS):
        u = prbs_signal(2048, 0.0125, 1, seed)
        u[0] = 0.0
        y = identify.simulate(TRUE, u, dt) + np.random.default_rng(seed + 1000).normal(
            0, NOISE, u.size
        )
        result = identify.random_signal_analysis(
            u,
            y,
            dt,
            lags=256,
            pad_factor=3,
            structure="lag2",
            fixed={"second_time_constant_s": 0.044},
            max_dead_time_s=0.1,
        )
        for key in z:
            z[key].append(
                (getattr(result.fit.model, key) - getattr(TRUE, key))
                / result.fit.standard_errors[key]
            )
    for values in z.values():
        _band(values)


def test_noise_free_fits_state_their_exactness():
    # the same record without noise: the errors and the stated uncertainty both vanish
    dt = 0.01
    u = np.concatenate([np.zeros(100), np.full(500, 0.0625)])
    fit = identify.fit_time_response(
        u, identify.simulate(TRUE, u, dt), dt, "lag2", fixed={"second_time_constant_s": 0.044}
    )
    assert fit.model.time_constant_s == pytest.approx(0.5, rel=1e-7)
    assert fit.standard_errors["time_constant_s"] < 1e-7
    assert "second_time_constant_s" not in fit.standard_errors  # held, not estimated
    row = fit.to_pandas()
    assert "se_time_constant_s" in row.columns and "standard_errors" not in row.columns
