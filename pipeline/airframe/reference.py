"""Linear reference model: the frequency response the estimated response function should approach.

TR-89's estimator sees the gust reconstructed at the vane (on the centreline, ``vane_m`` ahead of
the CG) and the CG acceleration, and forms A = P_av / P_vv (an H1 estimate). For the complete
linear model, with the gust a frozen 2-D field, that ratio is

    A(f) = Σ_j T_j(f) Γ(Ω, |y_j|) e^{iΩ(x_j − x_v)},     Ω = 2πf/V,

a sum over the points j where the airplane samples the field (the wing's strips at the AC and,
with unsteady lift, at the leading edge; the tail on the centreline), with T_j the transfer
function from the gust at point j to the CG acceleration and Γ the lateral coherency of the field
(:func:`pipeline.atmosphere.lateral_coherency`; 1 on the centreline). The exponential is the
frozen-field delay from the vane to the point. Spanwise averaging therefore enters A through the
cross-spectrum between the centreline and the strips: it lowers the gain where Γ < 1 and, since the
part of the strips' gust not coherent with the centreline still drives the airplane, it lowers
the coherency γ² = |A|² P_vv / P_aa, with P_aa = T C Tᴴ from the points' cross-spectral matrix
C_ij = Γ(Ω, |y_i − y_j|) e^{iΩ(x_i − x_j)} (normalised by the point spectrum).

T_j is assembled exactly as the simulation does it (:mod:`pipeline.airframe.hooks`):

- rigid body: x' = A x + b g + Σ_h b_h h from the central-difference linearisation of the JSBSim
  model itself (:meth:`pipeline.flight.Airplane.linearise_longitudinal`, with its hook columns),
  accel_up = −(ẇ − u₀ q) with u₀ = V cos α the trim body velocity;
- hook values as linear combinations of the point gusts, with the realised discrete Küssner filter
  (:func:`pipeline.airframe.unsteady.kussner_filter_response`) and the central-difference gust rate
  i sin(ωΔt)/Δt;
- bending: Q = q̄ S a_w [P_φ c_α x + G_φ/V] with c_α = ∂α/∂(u, w), the realised discrete modal
  response, and z_f q̈ added to the acceleration.

With ``stepping`` (:class:`RigidStepping`) the rigid body is stepped as JSBSim steps it instead of
integrated exactly: the inertial velocity by Adams–Bashforth 2, body rates and attitude by Euler,
α̇ from the previous frame. That turns the linear model into the exact linear counterpart of the
simulation (agreement ≈ 0.1 % from 0.3 to 10 Hz at 200 Hz), while the continuous model differs from
JSBSim by up to 2 % in the pitch-driven part of the response.

Not in the reference: the rolling motion (it does not couple into the vertical acceleration to
first order), instrument dynamics and noise, and the nonlinearity of the flight.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from pipeline.airframe import _checks
from pipeline.airframe.model import HOOK_NAMES, QUEEN_AIR, AirframeData, AirframeElements
from pipeline.airframe.planform import lift_weights
from pipeline.airframe.unsteady import kussner_filter_response

if TYPE_CHECKING:
    from matplotlib.figure import Figure


@dataclass(frozen=True, eq=False)
class ReferenceResponse:
    """Frequency response from the vane gust to the CG acceleration of the linear model.

    Attributes
    ----------
    f_hz : numpy.ndarray
        Frequencies [Hz].
    response : numpy.ndarray
        Complex A(f) = P_av / P_vv [(m/s²)/(m/s)]; phase convention of
        :mod:`pipeline.analysis.spectral` (a delay d gives −2πfd).
    rigid_response : numpy.ndarray
        The rigid-body part of ``response`` [(m/s²)/(m/s)].
    elastic_response : numpy.ndarray
        The bending mode's part of ``response`` [(m/s²)/(m/s)].
    coherency : numpy.ndarray
        Expected γ² between the vane gust and the acceleration (airframe only, no noise) [-].
    uniform_response : numpy.ndarray
        Response to a gust uniform over the span with the same elements, i.e. without the
        lateral decorrelation [(m/s²)/(m/s)].
    delay_s : float
        Pure delay already removed from the phases [s].
    elements : dict
        The elements the response was built with, and whether strips were used.
    """

    f_hz: np.ndarray
    response: np.ndarray
    rigid_response: np.ndarray
    elastic_response: np.ndarray
    coherency: np.ndarray
    uniform_response: np.ndarray
    delay_s: float
    elements: dict

    @property
    def gain(self) -> np.ndarray:
        """|A| [(m/s²)/(m/s)]."""
        return np.abs(self.response)

    @property
    def phase_rad(self) -> np.ndarray:
        """Phase of A in (−π, π] [rad]."""
        return np.angle(self.response)

    def remove_delay(self, delay_s: float) -> ReferenceResponse:
        """A copy with a further pure delay removed from the phase (as in TR-89's plots).

        Parameters
        ----------
        delay_s : float
            Delay to remove, positive when the output lags [s].
        """
        delay = _checks.finite("delay_s", delay_s)
        rotation = np.exp(2j * np.pi * self.f_hz * delay)
        return dataclasses.replace(
            self,
            response=self.response * rotation,
            rigid_response=self.rigid_response * rotation,
            elastic_response=self.elastic_response * rotation,
            uniform_response=self.uniform_response * rotation,
            delay_s=self.delay_s + delay,
        )

    def to_pandas(self) -> pd.DataFrame:
        """One row per frequency.

        Returns
        -------
        pandas.DataFrame
            ``f_hz, gain, phase_rad, coherency, gain_rigid, gain_elastic, gain_uniform``.
        """
        frame = pd.DataFrame(
            {
                "f_hz": self.f_hz,
                "gain": self.gain,
                "phase_rad": self.phase_rad,
                "coherency": self.coherency,
                "gain_rigid": np.abs(self.rigid_response),
                "gain_elastic": np.abs(self.elastic_response),
                "gain_uniform": np.abs(self.uniform_response),
            }
        )
        frame.attrs.update({"delay_s": self.delay_s, **self.elements})
        return frame

    def plot(self) -> Figure:
        """Gain, phase and expected coherency against frequency.

        Returns
        -------
        matplotlib.figure.Figure
            The figure (not shown).
        """
        from matplotlib.figure import Figure

        figure = Figure(figsize=(7, 7))
        gain, phase, coherency = figure.subplots(3, 1, sharex=True)
        gain.semilogy(self.f_hz, self.gain, label="complete")
        gain.semilogy(self.f_hz, np.abs(self.rigid_response), "--", label="rigid part")
        gain.semilogy(self.f_hz, np.abs(self.uniform_response), ":", label="uniform span")
        gain.set_ylabel("|A| [(m/s²)/(m/s)]")
        gain.legend(fontsize="small")
        phase.plot(self.f_hz, np.unwrap(self.phase_rad))
        phase.set_ylabel("phase [rad]")
        coherency.plot(self.f_hz, self.coherency)
        coherency.set_ylim(0.0, 1.05)
        coherency.set_ylabel("γ² [-]")
        coherency.set_xlabel("f [Hz]")
        return figure


#: Integration schemes by name: coefficients of the derivative history f_n, f_{n−1}, …
#: (x_{n+1} = x_n + Δt Σ c_j f_{n−j}), as JSBSim's FGPropagate applies them.
INTEGRATION_SCHEMES = {
    "euler": (1.0,),
    "trapezoidal": (0.5, 0.5),
    "adams_bashforth2": (1.5, -0.5),
    "adams_bashforth3": (23.0 / 12.0, -16.0 / 12.0, 5.0 / 12.0),
    "adams_bashforth4": (55.0 / 24.0, -59.0 / 24.0, 37.0 / 24.0, -9.0 / 24.0),
    "adams_bashforth5": (1901 / 720, -2774 / 720, 2616 / 720, -1274 / 720, 251 / 720),
}
#: JSBSim's integrator codes (``simulation/integrator/*``, enum FGPropagate::eIntegrateType).
JSBSIM_INTEGRATOR_CODES = {
    1: "euler",
    2: "trapezoidal",
    3: "adams_bashforth2",
    4: "adams_bashforth3",
    5: "adams_bashforth4",
    9: "adams_bashforth5",
}


@dataclass(frozen=True)
class RigidStepping:
    """How the flight model steps the rigid body, for a reference that matches it step by step.

    JSBSim integrates the inertial velocity with one scheme (``simulation/integrator/rate/
    translational``, default Adams–Bashforth 2), the body rates and the attitude with others
    (default rectangular Euler, which lags by half a step: 1.5 % of the pitch response at 200 Hz),
    and forms α̇ from the previous frame's accelerations. With these, the discrete reference agrees
    with JSBSim to about 0.1 % from 0.3 to 10 Hz (``tests/test_airframe.py``).

    Parameters
    ----------
    translational_rate : str
        Scheme of the velocity, a key of :data:`INTEGRATION_SCHEMES` [-].
    rotational_rate : str
        Scheme of the body rates [-].
    rotational_position : str
        Scheme of the attitude [-].
    alphadot_lag_steps : int
        Steps by which the α̇ the aerodynamics see lags (JSBSim: 1) [-].
    """

    translational_rate: str = "adams_bashforth2"
    rotational_rate: str = "euler"
    rotational_position: str = "euler"
    alphadot_lag_steps: int = 1

    def __post_init__(self):
        for name in ("translational_rate", "rotational_rate", "rotational_position"):
            value = getattr(self, name)
            if value not in INTEGRATION_SCHEMES:
                raise ValueError(
                    f"{name} must be one of {', '.join(map(repr, INTEGRATION_SCHEMES))}; "
                    f"got {value!r}"
                )
        if self.alphadot_lag_steps not in (0, 1):
            raise ValueError(f"alphadot_lag_steps must be 0 or 1; got {self.alphadot_lag_steps!r}")

    @classmethod
    def from_jsbsim(
        cls, translational_rate: int, rotational_rate: int, rotational_position: int
    ) -> RigidStepping:
        """From JSBSim's integrator codes (1 Euler, 2 trapezoidal, 3–5 and 9 Adams–Bashforth).

        Parameters
        ----------
        translational_rate : int
            Value of ``simulation/integrator/rate/translational`` [-].
        rotational_rate : int
            Value of ``simulation/integrator/rate/rotational`` [-].
        rotational_position : int
            Value of ``simulation/integrator/position/rotational`` [-].
        """
        names = []
        for label, code in (
            ("translational_rate", translational_rate),
            ("rotational_rate", rotational_rate),
            ("rotational_position", rotational_position),
        ):
            key = int(round(float(code)))
            if key not in JSBSIM_INTEGRATOR_CODES:
                raise ValueError(
                    f"{label}: JSBSim integrator code {code!r} has no discrete model "
                    f"(allowed {sorted(JSBSIM_INTEGRATOR_CODES)})"
                )
            names.append(JSBSIM_INTEGRATOR_CODES[key])
        return cls(*names)


def _scheme_polynomial(name: str, z_inverse: np.ndarray) -> np.ndarray:
    return sum(c * z_inverse**j for j, c in enumerate(INTEGRATION_SCHEMES[name]))


def _hook_columns(longitudinal, names) -> dict[str, np.ndarray]:
    columns = {}
    available = getattr(longitudinal, "hook_columns", {}) or {}
    for name in names:
        if name not in available:
            raise ValueError(
                f"longitudinal has no hook column '{name}' (it has {sorted(available)}); "
                "linearise a model with the gust hooks"
            )
        columns[name] = np.asarray(available[name], dtype=float)
    return columns


def reference_response(
    f_hz,
    longitudinal: Any,
    alpha_trim_rad: float,
    dynamic_pressure_pa: float,
    dt_s: float,
    elements: AirframeElements,
    data: AirframeData = QUEEN_AIR,
    strip_y_m=None,
    turbulence_model: str = "von_karman",
    scale_length_m: float | None = None,
    convention: str = "8785C",
    stepping: RigidStepping | None = None,
) -> ReferenceResponse:
    """The complete linear model's vane-gust → CG-acceleration response (module notes).

    Parameters
    ----------
    f_hz : array_like
        Frequencies, below the Nyquist frequency of ``dt_s`` [Hz].
    longitudinal : pipeline.flight.LongitudinalModel
        Rigid linearisation at the trim (``state_matrix``, ``gust_column``, ``hook_columns``,
        ``tas_mps``) [-].
    alpha_trim_rad : float
        Trim angle of attack (body velocity direction) [rad].
    dynamic_pressure_pa : float
        Trim dynamic pressure q̄ = ½ρV² [Pa].
    dt_s : float
        Simulation step of the flight (the discrete filters' step) [s].
    elements : AirframeElements
        Which elements are on [-].
    data : AirframeData
        Airplane data [-].
    strip_y_m : array_like, optional
        Centres of the spanwise strips when the gust field is 2-D; None for a 1-D field [m].
    turbulence_model : {"von_karman", "dryden", "power_law"}
        Field model, for the lateral coherency (only used with strips) [-].
    scale_length_m : float, optional
        Scale length of w in ``convention``; required with strips [m].
    convention : {"8785C", "1797"}
        Convention of ``scale_length_m`` [-].
    stepping : RigidStepping, optional
        Step the rigid body as the flight model does (discrete reference); None: the continuous
        linear model [-].

    Returns
    -------
    ReferenceResponse
        A(f), its rigid and elastic parts, the expected coherency and the uniform-span response.
    """
    if not isinstance(elements, AirframeElements):
        raise ValueError("elements must be an AirframeElements")
    if not isinstance(data, AirframeData):
        raise ValueError("data must be an AirframeData")
    if stepping is not None and not isinstance(stepping, RigidStepping):
        raise ValueError("stepping must be a RigidStepping or None")
    f = _checks.finite_array("f_hz", f_hz, ndim=(1,))
    dt = _checks.positive("dt_s", dt_s)
    if np.any(f < 0.0) or np.any(f >= 0.5 / dt):
        raise ValueError(f"f_hz must lie in [0, {0.5 / dt:g}) Hz (below the step's Nyquist)")
    rigid_model = _RigidModel(
        state_matrix=np.asarray(longitudinal.state_matrix, dtype=float),
        gust_column=np.asarray(longitudinal.gust_column, dtype=float),
        hooks=_hook_columns(longitudinal, HOOK_NAMES[:3]),
        tas=_checks.positive("longitudinal.tas_mps", longitudinal.tas_mps),
        alpha_trim=_checks.finite("alpha_trim_rad", alpha_trim_rad),
        q_bar=_checks.positive("dynamic_pressure_pa", dynamic_pressure_pa),
        dt=dt,
        stepping=stepping,
    )
    spanwise = strip_y_m is not None and len(np.atleast_1d(strip_y_m)) > 1
    if spanwise:
        strips = _checks.finite_array("strip_y_m", strip_y_m, ndim=(1,))
        if scale_length_m is None:
            raise ValueError("scale_length_m is required with strip_y_m")
        scale = _checks.positive("scale_length_m", scale_length_m)
    else:
        strips = np.array([0.0])
        scale = None
    lift = lift_weights(data.planform, strips) if spanwise else np.array([1.0])
    mode = elements.mode(data) if elements.bending_mode else elements.mode_shape(data)
    modal = mode.strip_weights(strips) if spanwise else np.array([mode.lift_participation])
    positions_x, positions_y, rigid, elastic = _point_responses(
        f, rigid_model, elements, data, mode, lift, modal, strips
    )
    tas = rigid_model.tas
    if spanwise:
        from pipeline.atmosphere import lateral_coherency

        omega = 2.0 * np.pi * f / tas
        with_vane = lateral_coherency(
            turbulence_model, omega[:, None], np.abs(positions_y)[None, :], scale, convention
        )
        between = lateral_coherency(
            turbulence_model,
            omega[:, None, None],
            np.abs(positions_y[:, None] - positions_y[None, :])[None, :, :],
            scale,
            convention,
        )
    else:
        with_vane = np.ones((f.size, positions_x.size))
        between = np.ones((f.size, positions_x.size, positions_x.size))
    omega_m = 2.0 * np.pi * f[:, None] / tas
    delays = np.exp(1j * omega_m * (positions_x[None, :] - data.vane_m))
    to_vane = with_vane * delays
    phase_between = np.exp(1j * omega_m[:, :, None] * (positions_x[:, None] - positions_x[None, :]))
    total = rigid + elastic
    response = np.sum(total * to_vane, axis=1)
    output_power = np.real(
        np.einsum("fi,fij,fj->f", total, between * phase_between, np.conj(total))
    )
    positive = output_power > 0.0
    coherency = np.where(
        positive, np.abs(response) ** 2 / np.where(positive, output_power, 1.0), 1.0
    )
    return ReferenceResponse(
        f_hz=f,
        response=response,
        rigid_response=np.sum(rigid * to_vane, axis=1),
        elastic_response=np.sum(elastic * to_vane, axis=1),
        coherency=np.minimum(coherency, 1.0),
        # the same elements with the gust uniform over the span (T_j does not depend on y_j)
        uniform_response=np.sum(total * delays, axis=1),
        delay_s=0.0,
        elements={
            **elements.to_dict(),
            "spanwise_strips": int(strips.size) if spanwise else 1,
            "stepping": "continuous" if stepping is None else "discrete",
        },
    )


@dataclass(frozen=True)
class _RigidModel:
    state_matrix: np.ndarray
    gust_column: np.ndarray
    hooks: dict
    tas: float
    alpha_trim: float
    q_bar: float
    dt: float
    stepping: RigidStepping | None

    @property
    def trim_velocity(self) -> tuple[float, float]:
        return self.tas * np.cos(self.alpha_trim), self.tas * np.sin(self.alpha_trim)

    def states(self, f: np.ndarray, forcing: np.ndarray):
        """States X and derivatives F (n_freq, 4, n_inputs) for the input columns ``forcing``."""
        a_matrix = self.state_matrix
        if self.stepping is None:
            s = 2j * np.pi * f
            system = s[:, None, None] * np.eye(4)[None] - a_matrix[None]
            states = np.linalg.solve(system, forcing)
            return states, a_matrix[None] @ states + forcing
        u0, w0 = self.trim_velocity
        # separate JSBSim's α̇ term from the converged linearisation: f = A0 x + B0 u + e α̇,
        # α̇ = k·f; the α̇ hook column is b = e / (1 − k·e)
        k_row = np.array([-w0, u0, 0.0, 0.0]) / self.tas**2
        column = self.hooks["alphadot_rad_s"]
        k_e = (k_row @ column) / (1.0 + k_row @ column)
        e_col = column * (1.0 - k_e)
        unlag = np.eye(4) - np.outer(e_col, k_row)
        a_open = unlag @ a_matrix
        b_open = np.einsum("ij,fjk->fik", unlag, forcing)
        z_inverse = np.exp(-2j * np.pi * f * self.dt)
        lag = z_inverse if self.stepping.alphadot_lag_steps else np.ones_like(z_inverse)
        lagged = np.linalg.inv(np.eye(4)[None] - lag[:, None, None] * np.outer(e_col, k_row)[None])
        # the velocity is integrated in the inertial frame: ũ = u + w0 θ, w̃ = w − u0 θ
        rotate = np.eye(4)
        rotate[0, 3], rotate[1, 3] = w0, -u0
        schemes = np.stack(
            [
                _scheme_polynomial(self.stepping.translational_rate, z_inverse),
                _scheme_polynomial(self.stepping.translational_rate, z_inverse),
                _scheme_polynomial(self.stepping.rotational_rate, z_inverse),
                _scheme_polynomial(self.stepping.rotational_position, z_inverse),
            ],
            axis=1,
        )
        weights = schemes[:, :, None] * rotate[None]  # D(z) T
        z = 1.0 / z_inverse
        system = (z - 1.0)[:, None, None] * rotate[None] - self.dt * weights @ lagged @ a_open
        states = np.linalg.solve(system, self.dt * weights @ lagged @ b_open)
        return states, lagged @ (a_open[None] @ states + b_open)


def _point_responses(f, rigid_model: _RigidModel, elements, data, mode, lift, modal, lateral_y):
    """Transfer functions T_j(f) from each sampling point's gust to the CG acceleration."""
    tas, dt = rigid_model.tas, rigid_model.dt
    n_strips = lift.size
    # sampling points: the strips at the AC, the strips at the leading edge, the tail
    x_points = [np.full(n_strips, data.wing_ac_m)]
    y_points = [np.asarray(lateral_y, dtype=float)]
    if elements.unsteady_lift:
        x_points.append(np.full(n_strips, data.wing_le_m))
        y_points.append(np.asarray(lateral_y, dtype=float))
    if elements.penetration:
        x_points.append(np.array([data.tail_m]))
        y_points.append(np.array([0.0]))
    positions_x = np.concatenate(x_points)
    positions_y = np.concatenate(y_points)
    n_points = positions_x.size

    base = np.zeros((f.size, n_points), dtype=complex)
    base[:, :n_strips] = lift
    if elements.unsteady_lift:
        lag = kussner_filter_response(f, dt, tas, data.chord_m)[:, None]
        wing = np.zeros_like(base)
        wing[:, n_strips : 2 * n_strips] = lift * lag
        modal_gust = np.zeros_like(base)
        modal_gust[:, n_strips : 2 * n_strips] = modal * lag
    else:
        wing = base
        modal_gust = np.zeros_like(base)
        modal_gust[:, :n_strips] = modal
    if elements.penetration:
        tail = np.zeros_like(base)
        tail[:, -1] = 1.0
    else:
        tail = base
    zero = np.zeros_like(base)
    hook_values = {
        "wing_alpha_correction_rad": (wing - base) / tas if elements.unsteady_lift else zero,
        "tail_alpha_correction_rad": (
            ((tail - base) - data.downwash_gradient * (wing - base))
            / ((1.0 - data.downwash_gradient) * tas)
            if (elements.unsteady_lift or elements.penetration)
            else zero
        ),
        # the simulation forms the gust rate by central differences on the step grid
        "alphadot_rad_s": (
            (1j * np.sin(2.0 * np.pi * f * dt) / dt)[:, None] * wing / tas
            if elements.penetration
            else zero
        ),
    }
    # input columns of the rigid body per point: (n_freq, 4, n_points)
    forcing = rigid_model.gust_column[None, :, None] * base[:, None, :]
    for name, values in hook_values.items():
        forcing = forcing + rigid_model.hooks[name][None, :, None] * values[:, None, :]
    states, derivatives = rigid_model.states(f, forcing)
    u0, w0 = rigid_model.trim_velocity
    # CG acceleration, positive up: −(ẇ − q u) with the derivatives of the same step
    rigid = -derivatives[:, 1, :] + u0 * states[:, 2, :]
    elastic = np.zeros_like(rigid)
    if elements.bending_mode:
        alpha_motion = (u0 * states[:, 1, :] - w0 * states[:, 0, :]) / tas**2
        force = (
            rigid_model.q_bar
            * data.planform.area_m2
            * data.wing_lift_slope_per_rad
            * (mode.lift_participation * alpha_motion + modal_gust / tas)
        )
        displacement, velocity = mode.discrete_modal_response(f, dt)
        natural = 2.0 * np.pi * mode.frequency_hz
        acceleration = (
            1.0 / mode.generalised_mass_kg
            - 2.0 * mode.damping_ratio * natural * velocity
            - natural**2 * displacement
        )[:, None] * force
        elastic = mode.fuselage_displacement * acceleration
    return positions_x, positions_y, rigid, elastic


@dataclass(frozen=True, eq=False)
class ResponseComparison:
    """An estimated response function against the reference, with the estimate's R(f) bound.

    Attributes
    ----------
    f_hz : numpy.ndarray
        Frequencies compared [Hz].
    estimate : numpy.ndarray
        Â(f) [(m/s²)/(m/s)].
    reference : numpy.ndarray
        A(f) of the linear model at the same frequencies [(m/s²)/(m/s)].
    rel_error : numpy.ndarray
        Goodman's R(f) of the estimate (NaN where undefined) [-].
    relative_difference : numpy.ndarray
        |Â − A| / |Â| [-].
    inside : numpy.ndarray
        Whether A lies in the estimate's region |Â − A| ≤ R |Â| (False where R is undefined) [-].
    confidence : float
        Confidence level of R [-].
    """

    f_hz: np.ndarray
    estimate: np.ndarray
    reference: np.ndarray
    rel_error: np.ndarray
    relative_difference: np.ndarray
    inside: np.ndarray
    confidence: float

    @property
    def n_defined(self) -> int:
        """Number of frequencies where R is defined [-]."""
        return int(np.sum(np.isfinite(self.rel_error)))

    @property
    def fraction_inside(self) -> float:
        """Fraction of the frequencies with a defined R where A lies in the region [-]."""
        defined = np.isfinite(self.rel_error)
        return float(np.mean(self.inside[defined])) if defined.any() else float("nan")

    def to_pandas(self) -> pd.DataFrame:
        """One row per frequency.

        Returns
        -------
        pandas.DataFrame
            ``f_hz, gain_estimate, gain_reference, phase_estimate_rad, phase_reference_rad,
            rel_error, relative_difference, inside``.
        """
        return pd.DataFrame(
            {
                "f_hz": self.f_hz,
                "gain_estimate": np.abs(self.estimate),
                "gain_reference": np.abs(self.reference),
                "phase_estimate_rad": np.angle(self.estimate),
                "phase_reference_rad": np.angle(self.reference),
                "rel_error": self.rel_error,
                "relative_difference": self.relative_difference,
                "inside": self.inside,
            }
        )

    def plot(self) -> Figure:
        """Gain and phase of estimate (with its R band) and reference.

        Returns
        -------
        matplotlib.figure.Figure
            The figure (not shown).
        """
        from matplotlib.figure import Figure

        figure = Figure(figsize=(7, 5.5))
        gain, phase = figure.subplots(2, 1, sharex=True)
        estimate = np.abs(self.estimate)
        band = np.where(np.isfinite(self.rel_error), self.rel_error, np.nan)
        gain.fill_between(
            self.f_hz, estimate * (1 - band), estimate * (1 + band), alpha=0.3, label="estimate ± R"
        )
        gain.plot(self.f_hz, estimate, label="estimate")
        gain.plot(self.f_hz, np.abs(self.reference), "k--", label="linear reference")
        gain.set_ylabel("|A| [(m/s²)/(m/s)]")
        gain.legend(fontsize="small")
        phase.plot(self.f_hz, np.angle(self.estimate), label="estimate")
        phase.plot(self.f_hz, np.angle(self.reference), "k--", label="reference")
        phase.set_ylabel("phase [rad]")
        phase.set_xlabel("f [Hz]")
        return figure


def compare_response(
    reference: ReferenceResponse, cross: Any, band_hz: tuple[float, float] = (0.0, 10.0)
) -> ResponseComparison:
    """Compare an estimated response (a :class:`pipeline.analysis.spectral.CrossSpectrum`).

    The reference is interpolated (real and imaginary parts, linearly) onto the estimate's
    frequencies when the grids differ; evaluate it on ``cross.f_hz`` to avoid that.

    Parameters
    ----------
    reference : ReferenceResponse
        The linear model's response, with the same delay convention as ``cross`` [-].
    cross : pipeline.analysis.spectral.CrossSpectrum
        Estimate with input the vane gust and output the CG acceleration [-].
    band_hz : tuple of float
        Frequencies compared, low < f ≤ high (f = 0 is excluded when low = 0) [Hz].

    Returns
    -------
    ResponseComparison
        Estimate, reference and the R(f) check per frequency.
    """
    if not isinstance(reference, ReferenceResponse):
        raise ValueError("reference must be a ReferenceResponse")
    low, high = (float(value) for value in band_hz)
    if not 0.0 <= low < high:
        raise ValueError(f"band_hz must be (low, high) with 0 <= low < high; got {band_hz!r}")
    f_cross = np.asarray(cross.f_hz, dtype=float)
    select = (f_cross > low) & (f_cross <= high)
    f = f_cross[select]
    if reference.f_hz.shape == f_cross.shape and np.allclose(reference.f_hz, f_cross):
        model = reference.response[select]
    else:
        model = np.interp(f, reference.f_hz, reference.response.real) + 1j * np.interp(
            f, reference.f_hz, reference.response.imag
        )
    estimate = np.asarray(cross.frequency_response)[select]
    rel_error = np.asarray(cross.rel_error, dtype=float)[select]
    difference = np.abs(estimate - model) / np.abs(estimate)
    inside = np.isfinite(rel_error) & (difference <= np.where(np.isfinite(rel_error), rel_error, 0))
    return ResponseComparison(
        f_hz=f,
        estimate=estimate,
        reference=model,
        rel_error=rel_error,
        relative_difference=difference,
        inside=inside,
        confidence=float(cross.confidence),
    )
