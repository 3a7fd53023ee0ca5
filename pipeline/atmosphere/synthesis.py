"""Frozen turbulence synthesised in space with the exact target spectrum.

Method
------
The field is a random real trigonometric series on a periodic grid x_j = j·dx,
j = 0 … N−1, period P = N·dx:

    w(x, y) = Σ_n Re[ Ŵ_n(y) e^{iΩ_n x} ],  Ω_n = 2πn/P,  0 ≤ Ω_n < π/dx,

with independent complex Gaussian amplitudes (random phases) whose variance is the target
spectrum sampled on the line: each mode n ≥ 1 carries variance Φ(Ω_n) ΔΩ, the constant term
Φ(0) ΔΩ/2, and the Nyquist line is left empty. No rational filter is involved. By Poisson's
summation formula the covariance of such a field is exactly the periodised correlation
Σ_m R(ξ + mP) of the band-limited process (spectrum Φ below π/dx, zero above; up to the
single empty Nyquist line), whatever ΔΩ is. Periodic wrap is avoided by making P ≥ ``length_m`` + ``margin_m``: two points of the
usable track [0, length_m] are never closer than ``margin_m`` through the wrap, and the default
margin (:func:`default_margin_m`) makes |R(margin)|/σ² < 1e-4.

What is omitted is the spectrum above the grid Nyquist π/dx (its variance fraction is
1 − ``sigma_field_mps``²/σ²). Sampled in time at x = V t with spacing V·Δt = m·dx, the record
sees that band-limited spectrum folded at the recorder's Nyquist: with the default
dx = V·Δt/2 (:func:`pipeline.atmosphere.stations.default_dx_m`) the content between the
recorder Nyquist and 2× it folds once, nothing from above. Choose dx = V·Δt for an alias-free
record with the analytic spectrum exactly up to its Nyquist.

2-D field (along track × span)
------------------------------
For lateral positions y_1 … y_K the amplitude vectors are Ŵ_n = A_n g_n with A_n A_nᵀ equal
to the one-sided cross-spectral matrix G(Ω_n; |y_j − y_k|) of
:func:`pipeline.atmosphere.spectra.lateral_cross_psd` (isotropic von Kármán or Dryden; the
power law uses the von Kármán coherency), A_n its Cholesky factor. Each strip is exact in
its auto-spectrum and every pair has the isotropic cross-spectrum. Only the vertical component
w has a lateral model; u and v fields are 1-D.

The cross-spectra need two modified Bessel functions per line and separation (≈ 0.3 s for the
70 000 lines of a 600 s TR-89 run), but A_n/√Φ(Ω_n), the Cholesky factor of the coherency
matrix, depends smoothly on ζ = asinh(ℓΩ) (ℓ the lateral length of
:func:`pipeline.atmosphere.spectra.lateral_coherency`): it is a function of c² = 1 + sinh²ζ
and b = cη/ℓ. So A is computed exactly at node lines spaced 0.01 apart in ζ (every line while
the lines are sparser than that, ≈ 750 nodes for a 600 s run) and in between A_n = √Φ(Ω_n) ×
a cubic spline in ζ through the nodes' A/√Φ (zero slope at ζ = 0, where the factor is even in
ζ). The auto-spectra, the variance and the random draws are those of the direct algorithm; the
largest error of an entry of A/√Φ is ≈ 2e-10 for the TR-89 field and below 4e-8 in every
regime tested (L from 5 to 1500 m, spans to 30 m, all three models); each line's covariance
A Aᵀ (positive semi-definite by construction) is within 2.5e-8 of G relative to Φ, and a
field differs from the directly factored one of the same seed by a few 1e-10 σ
(``tests/test_atmosphere_fast_paths.py``). Where a node's matrix is not positive definite
(points a few µm apart), every line is factored directly as before.

Sampling between grid points
----------------------------
:meth:`FrozenTurbulence.sample` evaluates the periodic quintic B-spline that interpolates the
grid values (coefficients computed exactly in the Fourier domain by dividing by the sampled
B-spline, B(θ) = (66 + 52 cos θ + 2 cos 2θ)/120). On grid points it returns the grid values.
Between them the spectral amplitude response is H(Ω) = sinc⁶(Ωdx/2π)/B(Ωdx)
(:func:`interpolation_gain`), with images at Ω + 2πk/dx of relative amplitude
sinc⁶(Ωdx/2π + k)/B(Ωdx). Power response H²: 1 − 7e-8 at a tenth of the grid Nyquist,
0.99946 at 0.4, 0.9971 at half the grid Nyquist; image power below 2e-6 for Ω ≤ 0.5 π/dx.
With dx = V·Δt/2 the loss is ≤ 0.3 % at the recorder's Nyquist and < 1e-4 below 25 Hz
(for Δt = 0.01 s).

Positions evenly stepped by a whole number m of grid steps, x_j = x_0 + m·j·dx to 1e-8 of a
grid step (a run's stations at every simulation step), share one set of six weights: the spline
is a 6-tap filter on every m-th coefficient. It differs from weights computed point by point
only by the rounding of x/dx (≈ 1e-11 grid steps on a 50 km track).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd
import scipy.fft
from numpy.lib.stride_tricks import sliding_window_view
from scipy import interpolate

from pipeline.atmosphere import _checks
from pipeline.atmosphere.patchy import PatchModulation, draw_patches
from pipeline.atmosphere.spectra import (
    VON_KARMAN_SCALE_RATIO,
    _lateral_length,
    lateral_cross_psd,
    psd,
    scale_8785c_m,
)

if TYPE_CHECKING:
    from matplotlib.figure import Figure

# Frequency lines per block when building the amplitudes: bounds the memory of the
# cross-spectral matrices. Draws are made in line order, so the field does not depend on it.
_LINES_PER_BLOCK = 1 << 15
# Spacing in ζ = asinh(ℓΩ) of the spectral lines where the spanwise factors are computed
# exactly; cubic spline in ζ between them (module notes: entry errors below 4e-8).
_FACTOR_NODE_STEP = 0.01
# Points per block when evaluating the spline.
_POINTS_PER_BLOCK = 1 << 14
# Lateral positions closer than this are the same position [m].
_SAME_POSITION_M = 1e-6
_SPLINE_OFFSETS = np.arange(-2, 4)
# Positions within this many grid steps of an evenly stepped series (a whole number of grid
# steps apart) are evaluated as that series: float rounding of x/dx is ~1e-11 on long tracks.
_STEP_TOLERANCE = 1e-8
# Largest field stored (1 GB of float64; synthesis peaks at about 2.5 times that).
_MAX_STORED_VALUES = 125_000_000


def default_margin_m(
    model: str,
    scale_m: float,
    component: str = "w",
    convention: str = "8785C",
) -> float:
    """Default periodic-wrap margin of a synthesized field.

    Parameters
    ----------
    model : str
        ``"von_karman"``, ``"dryden"`` or ``"power_law"`` [-].
    scale_m : float
        Scale length in ``convention`` (outer scale for the power law) [m].
    component : str
        ``"u"``, ``"v"`` or ``"w"`` [-].
    convention : str
        ``"8785C"`` or ``"1797"`` [-].

    Returns
    -------
    float
        10 aL for von Kármán (|R|/σ² < 3e-5), 10 L for Dryden (< 5e-5), 100 L for the power
        law, whose kinked spectrum makes R decay only as ξ⁻² (< 7e-5); L in 8785C
        convention [m].
    """
    scale = scale_8785c_m(model, scale_m, component, convention)
    if model == "von_karman":
        return 10.0 * VON_KARMAN_SCALE_RATIO * scale
    if model == "dryden":
        return 10.0 * scale
    return 100.0 * scale


def interpolation_gain(omega_radpm, dx_m: float) -> np.ndarray:
    """Amplitude response of the quintic-spline sampling between grid points.

    Parameters
    ----------
    omega_radpm : array_like
        Spatial frequency Ω, 0 ≤ Ω ≤ π/dx [rad/m].
    dx_m : float
        Grid spacing of the field [m].

    Returns
    -------
    numpy.ndarray
        H(Ω) = sinc⁶(Ωdx/2π) / B(Ωdx), B(θ) = (66 + 52 cos θ + 2 cos 2θ)/120 [-]: the factor
        on the baseband Fourier amplitude of the interpolated field; 1 on the grid itself.
    """
    dx = _checks.positive("dx_m", dx_m)
    omega = _checks.finite_array("omega_radpm", omega_radpm)
    theta = omega * dx
    return np.sinc(theta / (2.0 * math.pi)) ** 6 / _sampled_bspline(theta)


def _sampled_bspline(theta: np.ndarray) -> np.ndarray:
    # DTFT of the quintic B-spline sampled at the integers: [1, 26, 66, 26, 1]/120.
    return (66.0 + 52.0 * np.cos(theta) + 2.0 * np.cos(2.0 * theta)) / 120.0


def _quintic_bspline(s: np.ndarray) -> np.ndarray:
    a = np.abs(s)
    return (
        np.maximum(3.0 - a, 0.0) ** 5
        - 6.0 * np.maximum(2.0 - a, 0.0) ** 5
        + 15.0 * np.maximum(1.0 - a, 0.0) ** 5
    ) / 120.0


def _whole_steps(grid_position: np.ndarray) -> tuple[float, int] | None:
    """(u_0, m) if the positions are u_0 + m·j (whole m ≥ 1) to ``_STEP_TOLERANCE``, else None."""
    count = grid_position.size
    if count < 2:
        return None
    start = float(grid_position[0])
    step = round((float(grid_position[-1]) - start) / (count - 1))
    if step < 1:
        return None
    deviation = grid_position - (start + step * np.arange(count))
    if np.max(np.abs(deviation)) > _STEP_TOLERANCE:
        return None
    return start, step


def _evaluate_spline_steps(
    coefficients: np.ndarray, start: float, step: int, count: int
) -> np.ndarray:
    """The spline at u_j = start + step·j: one set of six weights, a 6-tap filter on the grid."""
    base = math.floor(start)
    weights = _quintic_bspline((start - base) - _SPLINE_OFFSETS)
    first = base + int(_SPLINE_OFFSETS[0])
    stop = first + step * (count - 1) + _SPLINE_OFFSETS.size
    if 0 <= first and stop <= coefficients.shape[1]:
        window = coefficients[:, first:stop]
    else:  # the taps reach across the periodic wrap
        window = np.take(coefficients, np.arange(first, stop), axis=1, mode="wrap")
    taps = sliding_window_view(window, _SPLINE_OFFSETS.size, axis=1)[:, ::step]
    out = np.empty((coefficients.shape[0], count))
    for block in range(0, count, _POINTS_PER_BLOCK):
        np.matmul(
            taps[:, block : block + _POINTS_PER_BLOCK],
            weights,
            out=out[:, block : block + _POINTS_PER_BLOCK],
        )
    return out


def _evaluate_spline(coefficients: np.ndarray, grid_position: np.ndarray) -> np.ndarray:
    """Periodic quintic B-spline with ``coefficients`` (K, N) at positions u = x/dx (M,)."""
    steps = _whole_steps(grid_position)
    if steps is not None:
        return _evaluate_spline_steps(coefficients, *steps, grid_position.size)
    return _evaluate_spline_points(coefficients, grid_position)


def _evaluate_spline_points(coefficients: np.ndarray, grid_position: np.ndarray) -> np.ndarray:
    """The spline at arbitrary positions u (M,): six weights per point."""
    n_grid = coefficients.shape[1]
    out = np.empty((coefficients.shape[0], grid_position.size))
    for start in range(0, grid_position.size, _POINTS_PER_BLOCK):
        u = grid_position[start : start + _POINTS_PER_BLOCK]
        base = np.floor(u)
        weights = _quintic_bspline((u - base)[:, None] - _SPLINE_OFFSETS[None, :])
        index = np.mod(base.astype(np.int64)[:, None] + _SPLINE_OFFSETS[None, :], n_grid)
        out[:, start : start + u.size] = np.einsum("kmj,mj->km", coefficients[:, index], weights)
    return out


def as_generator(seed) -> np.random.Generator:
    """Random generator from a seed.

    Parameters
    ----------
    seed : int or numpy.random.SeedSequence or numpy.random.Generator
        Non-negative integer seed, seed sequence, or a generator used (and advanced) as is [-].

    Returns
    -------
    numpy.random.Generator
        The generator.
    """
    if isinstance(seed, np.random.Generator):
        return seed
    if isinstance(seed, np.random.SeedSequence):
        return np.random.default_rng(seed)
    if isinstance(seed, numbers.Integral) and not isinstance(seed, bool) and seed >= 0:
        return np.random.default_rng(int(seed))
    raise ValueError(
        "seed must be a non-negative int, a numpy.random.SeedSequence or a "
        f"numpy.random.Generator; got {seed!r}"
    )


@dataclass(frozen=True, eq=False)
class FrozenTurbulence:
    """A synthesized frozen turbulence field w(x, y) (one velocity component).

    Attributes
    ----------
    model : str
        ``"von_karman"``, ``"dryden"`` or ``"power_law"`` [-].
    component : str
        ``"u"``, ``"v"`` or ``"w"`` [-].
    convention : str
        Convention of ``scale_m``, ``"8785C"`` or ``"1797"`` [-].
    slope : float or None
        Power-law slope [-], None for the other models.
    sigma_mps : float
        Requested standard deviation σ (of the full, not band-limited, spectrum) [m/s].
    scale_m : float
        Scale length in ``convention`` [m].
    length_m : float
        Usable track length; :meth:`sample` accepts 0 ≤ x ≤ ``length_m`` [m].
    dx_m : float
        Grid spacing [m].
    margin_m : float
        Periodic-wrap margin; the period is at least ``length_m`` + ``margin_m`` [m].
    y_m : tuple of float
        Lateral positions synthesized, sorted; always contains 0 (the centreline) [m].
    strip_y_m : tuple of float
        Centres of the equal spanwise strips (subset of ``y_m``), empty without a span [m].
    span_m : float or None
        Span divided into the strips [m].
    sigma_field_mps : float
        Exact ensemble standard deviation of the synthesized homogeneous field (band-limited
        at π/dx, before patch modulation) [m/s].
    spline_coefficients : numpy.ndarray
        Periodic quintic B-spline coefficients, shape (len(y_m), n_grid) [m/s].
    patches : PatchModulation or None
        Patch intensity modulation, None for homogeneous turbulence.
    """

    model: str
    component: str
    convention: str
    slope: float | None
    sigma_mps: float
    scale_m: float
    length_m: float
    dx_m: float
    margin_m: float
    y_m: tuple
    strip_y_m: tuple
    span_m: float | None
    sigma_field_mps: float
    spline_coefficients: np.ndarray
    patches: PatchModulation | None

    @property
    def n_grid(self) -> int:
        """Number of grid points N per lateral position [-]."""
        return int(self.spline_coefficients.shape[1])

    @property
    def period_m(self) -> float:
        """Period P = N·dx of the field along the track [m]."""
        return self.n_grid * self.dx_m

    @property
    def nyquist_radpm(self) -> float:
        """Grid Nyquist spatial frequency π/dx, the upper band edge of the field [rad/m]."""
        return math.pi / self.dx_m

    @property
    def grid_x_m(self) -> np.ndarray:
        """Grid positions x_j = j·dx within the usable track [m]."""
        count = int(math.floor(self.length_m / self.dx_m + 1e-9)) + 1
        return np.arange(count) * self.dx_m

    def _lateral_index(self, y_m) -> int:
        try:
            y = float(y_m)
        except (TypeError, ValueError):
            raise ValueError(f"y_m must be a number; got {y_m!r}") from None
        distance = np.abs(np.asarray(self.y_m) - y)
        index = int(np.argmin(distance))
        if distance[index] > _SAME_POSITION_M:
            allowed = ", ".join(f"{value:g}" for value in self.y_m)
            raise ValueError(f"y_m must be one of the synthesized lateral positions ({allowed}) m")
        return index

    def _track_positions(self, x_m) -> np.ndarray:
        x = _checks.finite_array("x_m", x_m)
        tolerance = 1e-9 * max(1.0, self.length_m)
        if x.size and (x.min() < -tolerance or x.max() > self.length_m + tolerance):
            raise ValueError(
                f"x_m must lie on the synthesized track [0, {self.length_m:g}] m; "
                f"got [{x.min():g}, {x.max():g}]"
            )
        return x

    def sample(self, x_m, y_m: float = 0.0):
        """Gust velocity at track positions x and lateral position y.

        Parameters
        ----------
        x_m : array_like
            Distance along the track, 0 ≤ x ≤ ``length_m`` [m]. On grid points the grid
            value is returned; between them the quintic spline (see the module notes).
        y_m : float
            Lateral position, one of ``y_m`` (0 = centreline, positive to starboard) [m].

        Returns
        -------
        float or numpy.ndarray
            Velocity, positive up for w [m/s]; a float for a scalar ``x_m``.
        """
        index = self._lateral_index(y_m)
        x = self._track_positions(x_m)
        flat = x.reshape(-1)
        values = _evaluate_spline(self.spline_coefficients[index : index + 1], flat / self.dx_m)[0]
        if self.patches is not None:
            values = values * self.patches.intensity_scale(flat)
        values = values.reshape(x.shape)
        return float(values) if values.ndim == 0 else values

    def sample_strips(self, x_m) -> np.ndarray:
        """Gust velocity at every spanwise strip centre.

        Parameters
        ----------
        x_m : array_like
            Distance along the track, 0 ≤ x ≤ ``length_m`` [m].

        Returns
        -------
        numpy.ndarray
            Shape ``x_m.shape + (len(strip_y_m),)`` [m/s].
        """
        if not self.strip_y_m:
            raise ValueError("sample_strips needs a field synthesized with span_m")
        x = self._track_positions(x_m)
        flat = x.reshape(-1)
        rows = [self._lateral_index(y) for y in self.strip_y_m]
        values = _evaluate_spline(self.spline_coefficients[rows], flat / self.dx_m).T
        if self.patches is not None:
            values = values * self.patches.intensity_scale(flat)[:, None]
        return values.reshape(x.shape + (len(rows),))

    def intensity_scale(self, x_m) -> np.ndarray:
        """Patch intensity multiplier s(x) (1 for homogeneous turbulence).

        Parameters
        ----------
        x_m : array_like
            Distance along the track [m].

        Returns
        -------
        numpy.ndarray
            s(x) [-].
        """
        x = _checks.finite_array("x_m", x_m)
        if self.patches is None:
            return np.ones_like(x)
        return self.patches.intensity_scale(x)

    def grid_values(self, y_m: float = 0.0) -> np.ndarray:
        """Field values on the grid points of the usable track.

        Parameters
        ----------
        y_m : float
            Lateral position, one of ``y_m`` [m].

        Returns
        -------
        numpy.ndarray
            Values at :attr:`grid_x_m` [m/s].
        """
        index = self._lateral_index(y_m)
        coefficients = self.spline_coefficients[index]
        # Grid values are the coefficients convolved with the sampled B-spline [1,26,66,26,1]/120.
        values = 66.0 * coefficients
        for shift, weight in ((1, 26.0), (2, 1.0)):
            values += weight * (np.roll(coefficients, shift) + np.roll(coefficients, -shift))
        values = values[: self.grid_x_m.size] / 120.0
        if self.patches is not None:
            values = values * self.patches.intensity_scale(self.grid_x_m)
        return values

    def to_pandas(self) -> pd.DataFrame:
        """Grid values as a table.

        Returns
        -------
        pandas.DataFrame
            Column ``x_m`` and one column ``gust_y<k>_mps`` per lateral position k of ``y_m``
            (``gust_mps`` when there is only the centreline) [m, m/s]; ``attrs["y_m"]`` lists
            the positions.
        """
        table = {"x_m": self.grid_x_m}
        if len(self.y_m) == 1:
            table["gust_mps"] = self.grid_values(0.0)
        else:
            for k, y in enumerate(self.y_m):
                table[f"gust_y{k}_mps"] = self.grid_values(y)
        frame = pd.DataFrame(table)
        frame.attrs["y_m"] = list(self.y_m)
        return frame

    def plot(self, x_range_m: tuple | None = None) -> Figure:
        """Plot the field along the track at every lateral position.

        Parameters
        ----------
        x_range_m : tuple of float, optional
            (start, end) of the track segment; default the first 20 scale lengths [m].

        Returns
        -------
        matplotlib.figure.Figure
            The figure (not shown).
        """
        from matplotlib.figure import Figure

        if x_range_m is None:
            x_range_m = (0.0, min(self.length_m, 20.0 * self.scale_m))
        start, end = (float(value) for value in x_range_m)
        if not 0.0 <= start < end <= self.length_m:
            raise ValueError(f"x_range_m must satisfy 0 <= start < end <= {self.length_m:g} m")
        x = np.linspace(start, end, 4000)
        figure = Figure(figsize=(9, 3.5))
        axes = figure.add_subplot()
        for y in self.y_m:
            axes.plot(x, self.sample(x, y), linewidth=0.8, label=f"y = {y:+.2f} m")
        axes.set_xlabel("distance along track x [m]")
        axes.set_ylabel(f"{self.component} gust [m/s]")
        axes.set_title(
            f"{self.model} σ = {self.sigma_mps:g} m/s, L = {self.scale_m:g} m ({self.convention})"
        )
        if len(self.y_m) > 1:
            axes.legend(fontsize="small", ncol=3)
        return figure


def _lateral_positions(span_m, n_strips, extra_y_m) -> tuple[tuple, tuple, float | None]:
    if isinstance(n_strips, bool) or not isinstance(n_strips, numbers.Integral) or n_strips < 1:
        raise ValueError(f"n_strips must be an integer >= 1; got {n_strips!r}")
    if span_m is None:
        if n_strips != 1:
            raise ValueError("span_m is required when n_strips > 1")
        strips: tuple = ()
        span = None
    else:
        span = _checks.positive("span_m", span_m)
        strips = tuple(-0.5 * span + (k + 0.5) * span / n_strips for k in range(int(n_strips)))
    extra = tuple(float(value) for value in _checks.finite_array("extra_y_m", extra_y_m).ravel())
    positions: list[float] = []
    for y in sorted((0.0, *strips, *extra)):
        if not positions or y - positions[-1] > _SAME_POSITION_M:
            positions.append(y)
    # Snap strip centres to the stored positions so lookups are exact.
    strips = tuple(min(positions, key=lambda p, s=s: abs(p - s)) for s in strips)
    return tuple(positions), strips, span


def _block_factors(cross: np.ndarray) -> np.ndarray:
    """Factor A with A Aᵀ = S for a stack of symmetric PSD matrices (Cholesky, else eigh)."""
    try:
        return np.linalg.cholesky(cross)
    except np.linalg.LinAlgError:
        # Near-singular blocks (points almost fully coherent): symmetric square root.
        eigenvalues, eigenvectors = np.linalg.eigh(cross)
        return eigenvectors * np.sqrt(np.maximum(eigenvalues, 0.0))[:, None, :]


class _SpanwiseFactors:
    """A(Ω) g for factors A with A Aᵀ = G(Ω), the cross-spectral matrix of the lateral positions.

    Exact (Cholesky of G) at node lines spaced ``node_step`` apart in ζ = asinh(ℓΩ); at every
    line √Φ(Ω) times the cubic spline in ζ through the nodes' A/√Φ (the Cholesky factor of the
    coherency matrix, smooth in ζ). ``node_step=0``, σ = 0, or a matrix that is not positive
    definite at a node (where the fallback square root is not smooth) makes every line exact.
    """

    def __init__(
        self, model, sigma, scale, convention, slope, positions, d_omega, n_lines, node_step
    ):
        self._spectrum = (model, sigma, scale, convention, slope)
        separations = np.abs(np.subtract.outer(np.asarray(positions), np.asarray(positions)))
        distinct, inverse = np.unique(np.round(separations, 9), return_inverse=True)
        self._distinct = distinct
        self._inverse = inverse.reshape(separations.shape)
        self._d_omega = d_omega
        self._pieces = None
        if node_step <= 0.0 or sigma == 0.0:
            return
        self._ell = _lateral_length(model, scale, convention)[1]
        zeta_last = math.asinh(self._ell * (n_lines - 1) * d_omega)
        targets = np.sinh(np.arange(math.ceil(zeta_last / node_step) + 1) * node_step)
        nodes = np.unique(np.minimum(np.rint(targets / (self._ell * d_omega)), n_lines - 1))
        if nodes.size >= n_lines:
            return
        omega = nodes * d_omega
        try:
            exact = np.linalg.cholesky(self._cross(omega))
        except np.linalg.LinAlgError:
            return
        normalised = exact / np.sqrt(self._auto(omega))[:, None, None]
        self._node_zeta = np.arcsinh(self._ell * omega)
        # A/√Φ depends on c² = 1 + sinh²ζ: even in ζ, so its slope at ζ = 0 is zero
        spline = interpolate.CubicSpline(
            self._node_zeta,
            normalised.reshape(nodes.size, -1),
            bc_type=((1, np.zeros(normalised[0].size)), "not-a-knot"),
        )
        # piece p: coefficients of (ζ − ζ_p)³, ², ¹, ⁰ for the K² entries, shape (4, K²)
        self._pieces = np.ascontiguousarray(spline.c.transpose(1, 0, 2))

    def _cross(self, omega: np.ndarray) -> np.ndarray:
        model, sigma, scale, convention, slope = self._spectrum
        cross = lateral_cross_psd(
            model, omega[:, None], self._distinct[None, :], sigma, scale, convention, slope=slope
        )
        return cross[:, self._inverse]

    def _auto(self, omega: np.ndarray) -> np.ndarray:
        model, sigma, scale, convention, slope = self._spectrum
        return psd(model, omega, sigma, scale, "w", convention, slope=slope)

    def _interpolated(self, omega: np.ndarray) -> np.ndarray:
        # Ascending lines fall into runs of one spline piece each: one small matmul per run.
        zeta = np.arcsinh(self._ell * omega)
        piece = np.searchsorted(self._node_zeta, zeta, side="right") - 1
        piece = np.clip(piece, 0, self._pieces.shape[0] - 1)
        offset = zeta - self._node_zeta[piece]
        powers = np.stack((offset**3, offset**2, offset, np.ones_like(offset)), axis=1)
        factors = np.empty((omega.size, self._pieces.shape[2]))
        starts = np.flatnonzero(np.diff(piece, prepend=-1))
        for first, stop in zip(starts, np.append(starts[1:], omega.size), strict=True):
            np.matmul(powers[first:stop], self._pieces[piece[first]], out=factors[first:stop])
        size = self._inverse.shape[0]
        return factors.reshape(omega.size, size, size)

    def times(self, lines: np.ndarray, normal: np.ndarray, auto: np.ndarray) -> np.ndarray:
        """A(Ω_n) g_n, g = normal[..., 0] + i normal[..., 1], for ascending spectral lines n.

        ``lines`` (m,), ``normal`` (m, K, 2), ``auto`` Φ(Ω_n) (m,); returns (m, K) complex.
        """
        omega = lines * self._d_omega
        if self._pieces is None:
            phasors = normal[..., 0] + 1j * normal[..., 1]
            return np.einsum("mij,mj->mi", _block_factors(self._cross(omega)), phasors)
        parts = self._interpolated(omega) @ normal
        parts *= np.sqrt(auto)[:, None, None]
        return parts[..., 0] + 1j * parts[..., 1]


def _amplitudes(
    model,
    sigma,
    scale,
    component,
    convention,
    slope,
    positions,
    n_grid,
    dx,
    rng,
    node_step=_FACTOR_NODE_STEP,
) -> tuple[np.ndarray, float]:
    """Fourier amplitudes Ŵ (K, N/2+1) of the field (prefiltered for the spline) and its σ²."""
    n_lines = n_grid // 2 + 1
    d_omega = 2.0 * math.pi / (n_grid * dx)
    n_positions = len(positions)
    if n_positions > 1:
        spanwise = _SpanwiseFactors(
            model, sigma, scale, convention, slope, positions, d_omega, n_lines - 1, node_step
        )
    amplitudes = np.zeros((n_positions, n_lines), dtype=complex)
    variance = 0.0
    line_scale = 0.5 * n_grid * math.sqrt(d_omega)
    # Lines 0 .. N/2-1; the Nyquist line stays empty (a real cosine there is not stationary).
    for start in range(0, n_lines - 1, _LINES_PER_BLOCK):
        stop = min(start + _LINES_PER_BLOCK, n_lines - 1)
        lines = np.arange(start, stop)
        omega = lines * d_omega
        auto = psd(model, omega, sigma, scale, component, convention, slope=slope)
        normal = rng.standard_normal((lines.size, n_positions, 2))
        weights = np.full(lines.size, line_scale)
        if start == 0:
            # Constant term: real, variance Φ(0)ΔΩ/2 (the trapezoid end of ∫Φ dΩ).
            normal[0, :, 1] = 0.0
            weights[0] = n_grid * math.sqrt(0.5 * d_omega)
            variance += 0.5 * auto[0] * d_omega
            variance += float(np.sum(auto[1:])) * d_omega
        else:
            variance += float(np.sum(auto)) * d_omega
        if n_positions == 1:
            phasors = normal[..., 0] + 1j * normal[..., 1]
            block = np.einsum("mij,mj->mi", np.sqrt(auto)[:, None, None], phasors)
        else:
            block = spanwise.times(lines, normal, auto)
        block *= weights[:, None]
        amplitudes[:, start:stop] = block.T
    theta = 2.0 * math.pi * np.arange(n_lines) / n_grid
    amplitudes /= _sampled_bspline(theta)[None, :]
    return amplitudes, variance


def synthesize(
    model: str,
    sigma_mps: float,
    scale_m: float,
    length_m: float,
    dx_m: float,
    seed,
    span_m: float | None = None,
    n_strips: int = 1,
    *,
    component: str = "w",
    convention: str = "8785C",
    slope: float | None = None,
    extra_y_m=(),
    margin_m: float | None = None,
    patch_length_m: float | None = None,
    patch_log_sigma_sd: float = 0.5,
    patch_transition_m: float | None = None,
) -> FrozenTurbulence:
    """Synthesize a frozen turbulence field along the track (and across the span).

    See the module notes for the method, the periodic wrap, the band limit and the
    interpolation. Same ``seed`` → bit-identical field; the amplitudes are drawn first and the
    patches after them, so a patchy field equals the homogeneous field of the same seed times
    :meth:`FrozenTurbulence.intensity_scale`.

    Parameters
    ----------
    model : str
        ``"von_karman"``, ``"dryden"`` or ``"power_law"`` [-].
    sigma_mps : float
        Standard deviation σ of the component (of the full spectrum) [m/s].
    scale_m : float
        Scale length L of the component in ``convention`` (outer scale for the power law),
        e.g. from :func:`pipeline.atmosphere.mil_scale_length_m` [m].
    length_m : float
        Usable track length, from x = 0 (see :func:`pipeline.atmosphere.track_layout`) [m].
    dx_m : float
        Grid spacing; the field holds wavenumbers below π/dx. Default choice
        dx = V·Δt/2 (:func:`pipeline.atmosphere.default_dx_m`) [m].
    seed : int or numpy.random.SeedSequence or numpy.random.Generator
        Randomness; a generator is used and advanced [-].
    span_m : float, optional
        Span b divided into ``n_strips`` equal strips with centres −b/2 + (k + ½) b/n [m].
    n_strips : int
        Number of spanwise strips (needs ``span_m`` when > 1) [-].
    component : str
        ``"u"``, ``"v"`` or ``"w"``; only ``"w"`` can have several lateral positions [-].
    convention : str
        ``"8785C"`` or ``"1797"`` convention of ``scale_m`` [-].
    slope : float, optional
        Power-law slope < −1 [-], default −5/3; only for ``model="power_law"``.
    extra_y_m : sequence of float
        Further lateral positions to synthesize coherently (the centreline 0 is always
        included) [m].
    margin_m : float, optional
        Periodic-wrap margin; default :func:`default_margin_m` [m].
    patch_length_m : float, optional
        Patch length P for patchy turbulence (see :mod:`pipeline.atmosphere.patchy`); None for
        homogeneous turbulence. Patches should be much longer than ``scale_m`` [m].
    patch_log_sigma_sd : float
        Standard deviation τ of ln(σ_patch/σ) [-].
    patch_transition_m : float, optional
        Blend length at patch boundaries, ≤ P; default P/5 [m].

    Returns
    -------
    FrozenTurbulence
        The field; sample it with :meth:`FrozenTurbulence.sample`.
    """
    _checks.choice("model", model, _checks.MODELS)
    _checks.choice("component", component, _checks.COMPONENTS)
    _checks.choice("convention", convention, _checks.CONVENTIONS)
    sigma = _checks.non_negative("sigma_mps", sigma_mps)
    scale = _checks.positive("scale_m", scale_m)
    slope = _checks.slope_for(model, slope)
    length = _checks.positive("length_m", length_m)
    dx = _checks.positive("dx_m", dx_m)
    if dx >= length:
        raise ValueError(f"dx_m must be smaller than length_m ({length:g} m); got {dx:g}")
    margin = (
        default_margin_m(model, scale, component, convention)
        if margin_m is None
        else _checks.non_negative("margin_m", margin_m)
    )
    positions, strips, span = _lateral_positions(span_m, n_strips, extra_y_m)
    if len(positions) > 1 and component != "w":
        raise ValueError("only component='w' has a lateral model; use span_m=None for u and v")
    patchy = patch_length_m is not None
    if patchy:
        patch_length = _checks.positive("patch_length_m", patch_length_m)
        tau = _checks.non_negative("patch_log_sigma_sd", patch_log_sigma_sd)
        transition = (
            0.2 * patch_length
            if patch_transition_m is None
            else _checks.non_negative("patch_transition_m", patch_transition_m)
        )
        if transition > patch_length:
            raise ValueError(
                f"patch_transition_m must be <= patch_length_m ({patch_length:g}); got {transition:g}"
            )
    rng = as_generator(seed)

    minimum_points = max(16, math.ceil((length + margin) / dx))
    n_grid = scipy.fft.next_fast_len(minimum_points, real=True)
    while n_grid % 2:
        n_grid = scipy.fft.next_fast_len(n_grid + 1, real=True)
    if n_grid * len(positions) > _MAX_STORED_VALUES:
        raise ValueError(
            f"dx_m={dx:g} m over length_m + margin_m = {length + margin:g} m with "
            f"{len(positions)} lateral positions needs {n_grid * len(positions) * 8e-9:.1f} GB; "
            "increase dx_m or shorten length_m"
        )

    amplitudes, variance = _amplitudes(
        model, sigma, scale, component, convention, slope, positions, n_grid, dx, rng
    )
    coefficients = scipy.fft.irfft(amplitudes, n=n_grid, axis=1, overwrite_x=True)
    del amplitudes
    coefficients.setflags(write=False)
    patches = draw_patches(length, patch_length, tau, transition, rng) if patchy else None
    return FrozenTurbulence(
        model=model,
        component=component,
        convention=convention,
        slope=slope,
        sigma_mps=sigma,
        scale_m=scale,
        length_m=length,
        dx_m=dx,
        margin_m=margin,
        y_m=positions,
        strip_y_m=strips,
        span_m=span,
        sigma_field_mps=math.sqrt(variance),
        spline_coefficients=coefficients,
        patches=patches,
    )
