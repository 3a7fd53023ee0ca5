"""The synthesis's fast paths against the direct algorithm they replace.

Two shortcuts (module notes of pipeline.atmosphere.synthesis):

* spanwise factors: exact Cholesky factors of the cross-spectral matrix at node lines spaced
  0.01 apart in ζ = asinh(ℓΩ), a cubic spline in ζ in between, instead of a Cholesky factor
  (two modified Bessel functions per separation) at every line;
* sampling: positions evenly stepped by a whole number of grid steps (every simulation step of
  a run) as one 6-tap filter with one set of spline weights, instead of weights per point.

The reference is the direct algorithm, kept here verbatim (``_reference_amplitudes``, the
synthesis before the shortcut) and in the module (``_evaluate_spline_points``). Where nothing
is approximated the outputs are bit-identical; elsewhere the tolerances are stated with
their reason.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from pipeline.atmosphere import psd, station_gusts, synthesis, synthesize, track_layout
from pipeline.atmosphere.spectra import lateral_cross_psd
from pipeline.atmosphere.synthesis import (
    _block_factors,
    _evaluate_spline,
    _evaluate_spline_points,
    _SpanwiseFactors,
)

# Queen Air-like geometry: 8 strips over a 14 m span plus the centreline (9 positions).
SPAN_M = 13.98
# The interpolated factors' largest error per entry of A/√Φ, measured 1.2e-10 for the
# default TR-89 field and 3.5e-8 in the worst regime tried (L = 5 m, 30 m span, Dryden);
# an error ε per entry changes each line's covariance by at most 2Kε relative.
FACTOR_TOLERANCE = 1e-7


def _reference_amplitudes(
    model, sigma, scale, component, convention, slope, positions, n_grid, dx, rng
):
    # The synthesis's amplitudes before the spanwise shortcut: a Cholesky factor per line.
    n_lines = n_grid // 2 + 1
    d_omega = 2.0 * math.pi / (n_grid * dx)
    n_positions = len(positions)
    separations = np.abs(np.subtract.outer(np.asarray(positions), np.asarray(positions)))
    distinct, inverse = np.unique(np.round(separations, 9), return_inverse=True)
    inverse = inverse.reshape(separations.shape)
    amplitudes = np.zeros((n_positions, n_lines), dtype=complex)
    variance = 0.0
    line_scale = 0.5 * n_grid * math.sqrt(d_omega)
    for start in range(0, n_lines - 1, synthesis._LINES_PER_BLOCK):
        lines = np.arange(start, min(start + synthesis._LINES_PER_BLOCK, n_lines - 1))
        omega = lines * d_omega
        auto = psd(model, omega, sigma, scale, component, convention, slope=slope)
        if n_positions == 1:
            factors = np.sqrt(auto)[:, None, None]
        else:
            cross = lateral_cross_psd(
                model, omega[:, None], distinct[None, :], sigma, scale, convention, slope=slope
            )
            factors = _block_factors(cross[:, inverse])
        normal = rng.standard_normal((lines.size, n_positions, 2))
        phasors = normal[..., 0] + 1j * normal[..., 1]
        weights = np.full(lines.size, line_scale)
        if start == 0:
            phasors[0] = normal[0, :, 0]
            weights[0] = n_grid * math.sqrt(0.5 * d_omega)
            variance += 0.5 * auto[0] * d_omega
            variance += float(np.sum(auto[1:])) * d_omega
        else:
            variance += float(np.sum(auto)) * d_omega
        block = np.einsum("mij,mj->mi", factors, phasors) * weights[:, None]
        amplitudes[:, lines] = block.T
    theta = 2.0 * math.pi * np.arange(n_lines) / n_grid
    amplitudes /= synthesis._sampled_bspline(theta)[None, :]
    return amplitudes, variance


CASES = {
    "von_karman_strips": dict(model="von_karman", scale_m=342.6, span_m=SPAN_M, n_strips=8),
    "von_karman_patchy_strips": dict(
        model="von_karman", scale_m=342.6, span_m=SPAN_M, n_strips=8, patch_length_m=1500.0
    ),
    "dryden_strips": dict(model="dryden", scale_m=150.0, span_m=15.0, n_strips=4),
    "power_law_strips": dict(model="power_law", scale_m=300.0, span_m=15.0, n_strips=5, slope=-2.0),
    "von_karman_centreline": dict(model="von_karman", scale_m=342.6),
    "von_karman_u_patchy": dict(
        model="von_karman", scale_m=342.6, component="u", patch_length_m=1500.0
    ),
}


def _field(case, seed, length_m=3000.0, dx_m=0.375):
    return synthesize(sigma_mps=1.0, length_m=length_m, dx_m=dx_m, seed=seed, **CASES[case])


@pytest.mark.parametrize("case", sorted(CASES))
@pytest.mark.parametrize("seed", [3, 58001])
def test_field_matches_the_direct_algorithm(case, seed, monkeypatch):
    fast = _field(case, seed)
    monkeypatch.setattr(synthesis, "_amplitudes", _reference_amplitudes)
    direct = _field(case, seed)
    assert fast.sigma_field_mps == direct.sigma_field_mps  # from the auto-spectra alone
    if len(fast.y_m) == 1:
        # nothing approximated for one lateral position: the same numbers
        np.testing.assert_array_equal(fast.spline_coefficients, direct.spline_coefficients)
    else:
        # field error ≤ √K · FACTOR_TOLERANCE · σ in RMS (module notes); measured ~1e-10 σ
        difference = np.max(np.abs(fast.spline_coefficients - direct.spline_coefficients))
        assert difference < FACTOR_TOLERANCE * fast.sigma_field_mps
    if fast.patches is not None:
        x = np.linspace(0.0, fast.length_m, 5001)
        np.testing.assert_array_equal(fast.intensity_scale(x), direct.intensity_scale(x))


def test_exact_lines_reproduce_the_direct_algorithm_bit_for_bit():
    # node_step = 0: every line exact, the direct algorithm's numbers
    positions = synthesis._lateral_positions(SPAN_M, 8, ())[0]
    args = ("von_karman", 1.0, 342.6, "w", "8785C", None, positions, 8192, 0.375)
    fast, fast_variance = synthesis._amplitudes(*args, np.random.default_rng(5), node_step=0.0)
    direct, direct_variance = _reference_amplitudes(*args, np.random.default_rng(5))
    np.testing.assert_array_equal(fast, direct)
    assert fast_variance == direct_variance


STRIPS = synthesis._lateral_positions(SPAN_M, 8, ())[0]
FACTOR_CASES = [
    # model, scale [m], lateral positions [m], grid points, dx [m], slope
    ("von_karman", 342.6, STRIPS, 40_000, 0.375, None),
    ("dryden", 342.6, STRIPS, 40_000, 0.375, None),
    ("power_law", 342.6, STRIPS, 40_000, 0.375, -2.2),
    ("von_karman", 20.0, STRIPS, 40_000, 0.375, None),
    ("von_karman", 1500.0, STRIPS, 40_000, 0.05, None),
    ("dryden", 5.0, tuple(np.linspace(-15.0, 15.0, 7)), 20_000, 0.375, None),
    # 2 µm apart: Cholesky succeeds but its entries are set by rounding (1−γ ~ 1e-14);
    # only the covariance is meaningful there
    ("von_karman", 342.6, (0.0, 2e-6, 3.0), 40_000, 0.375, None),
]


@pytest.mark.parametrize("model, scale, positions, n_grid, dx, slope", FACTOR_CASES)
def test_interpolated_factors_match_cholesky_at_every_line(
    model, scale, positions, n_grid, dx, slope
):
    n_lines = n_grid // 2
    d_omega = 2.0 * math.pi / (n_grid * dx)
    omega = np.arange(n_lines) * d_omega
    factors = _SpanwiseFactors(
        model, 1.3, scale, "8785C", slope, positions, d_omega, n_lines, synthesis._FACTOR_NODE_STEP
    )
    assert factors._pieces is not None  # the interpolated path is what is tested
    auto = psd(model, omega, 1.3, scale, "w", "8785C", slope=slope)
    interpolated = factors._interpolated(omega) * np.sqrt(auto)[:, None, None]
    target = factors._cross(omega)
    if np.diff(positions).min() > 1e-3:
        exact = _block_factors(target)
        error = np.abs(interpolated - exact) / np.sqrt(auto)[:, None, None]
        assert error.max() < FACTOR_TOLERANCE
    # the covariance the field gets, A Aᵀ, against G, relative to the auto-spectrum
    covariance = interpolated @ np.swapaxes(interpolated, 1, 2)
    error = np.abs(covariance - target) / auto[:, None, None]
    assert error.max() < 2 * len(positions) * FACTOR_TOLERANCE


def test_nearly_coincident_positions_fall_back_to_exact_lines():
    # three positions 1.5 µm apart (Dryden): the coherency matrix is singular to rounding,
    # Cholesky fails at a node and every line is factored directly (the symmetric square
    # root used then is not smooth in Ω, so it is not interpolated)
    positions = (0.0, 1.5e-6, 3e-6)
    d_omega = 2.0 * math.pi / (4096 * 0.375)
    factors = _SpanwiseFactors("dryden", 1.0, 342.6, "8785C", None, positions, d_omega, 2048, 0.01)
    assert factors._pieces is None
    args = ("dryden", 1.0, 342.6, "w", "8785C", None, positions, 4096, 0.375)
    fast, _ = synthesis._amplitudes(*args, np.random.default_rng(9))
    direct, _ = _reference_amplitudes(*args, np.random.default_rng(9))
    np.testing.assert_array_equal(fast, direct)


def test_same_seed_same_field_on_the_fast_paths():
    a = _field("von_karman_patchy_strips", 11)
    b = _field("von_karman_patchy_strips", 11)
    np.testing.assert_array_equal(a.spline_coefficients, b.spline_coefficients)
    x = 20.0 + 0.375 * np.arange(7000)
    np.testing.assert_array_equal(a.sample_strips(x), b.sample_strips(x))


@pytest.mark.parametrize(
    "start, step, count",
    [
        (14.213333, 1, 20_000),  # a station's offset: a fraction of a grid step
        (0.0, 1, 20_000),  # starts on the grid at x = 0: taps reach across the wrap
        (7.0, 2, 9_000),  # on grid points, every second one
        (3.7, 3, 5_000),
        (7990.5, 1, 5),  # the last points of the period: taps wrap at the end
        (100.25, 1, 2),
    ],
)
def test_evenly_stepped_sampling_matches_per_point_weights(start, step, count):
    coefficients = np.random.default_rng(2).standard_normal((3, 8000))
    u = start + step * np.arange(count)
    fast = _evaluate_spline(coefficients, u)
    # each point's own weights see u − floor(u) rounded (~1e-12 here); the filter uses one set
    np.testing.assert_allclose(fast, _evaluate_spline_points(coefficients, u), rtol=0, atol=1e-9)


@pytest.mark.parametrize(
    "u",
    [
        0.5 + np.arange(100) * 1.5,  # not a whole number of grid steps apart
        np.sort(np.random.default_rng(4).uniform(0, 7000, 300)),  # uneven
        np.array([3.2]),  # one point
        3.0 + np.arange(50) * 1.0 + np.r_[np.zeros(49), 1e-6],  # one point 1e-6 steps off
    ],
)
def test_other_positions_use_per_point_weights(u):
    coefficients = np.random.default_rng(2).standard_normal((2, 8000))
    assert synthesis._whole_steps(u) is None
    np.testing.assert_array_equal(
        _evaluate_spline(coefficients, u), _evaluate_spline_points(coefficients, u)
    )


def test_station_gusts_of_a_run_match_per_point_sampling():
    # a run's CG series (start + V·t on the step times) at the field's own grid step
    tas, dt = 75.0, 0.005
    offsets = {"wing": 0.0, "vane": 4.46, "tail": -5.33}
    t = np.arange(-1000, 11_000) * dt
    layout = track_layout(float(t[-1] - t[0]) + dt, tas, offsets)
    field = synthesize(
        "von_karman", 1.0, 342.6, layout.length_m, tas * dt, 1, span_m=SPAN_M, n_strips=8
    )
    cg_m = layout.cg_start_m + tas * (t - t[0])
    gusts = station_gusts(field, cg_m, offsets, strip_station="wing")
    for name, offset in offsets.items():
        u = (cg_m + offset) / field.dx_m
        row = field._lateral_index(0.0)
        reference = _evaluate_spline_points(field.spline_coefficients[row : row + 1], u)[0]
        np.testing.assert_allclose(gusts.gust_mps[name], reference, rtol=0, atol=1e-9)
