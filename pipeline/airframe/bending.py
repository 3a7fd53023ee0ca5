"""The wing's first symmetric bending mode, excited by the wing's gust and manoeuvre lift.

Mode shape
----------
One free–free symmetric mode. The wing bends like the first mode of a uniform cantilever clamped
at the centreline, ψ(η) with η = 2|y|/b and ψ(1) = 1,

    ψ(η) = [cosh βη − cos βη − σ (sinh βη − sin βη)] / 2,   β = 1.8751, σ = 0.7341,

and the fuselage (a rigid point mass at the CG, which carries the instruments) moves by z_f so
that the mode has no momentum: the total displacement is φ(y) = ψ(2|y|/b) + z_f with

    z_f = − Σ m_i ψ_i / M            (sum over all masses; M the airplane's mass).

The wing's masses are assumed to lie at the CG's longitudinal station, so the mode has no angular
momentum in pitch either, and the fuselage translates without pitching (the gyro does not see the
mode). The modal coordinate q is the tip deflection relative to the fuselage [m]; the physical
vertical displacement is φ(y)·q, positive up.

Masses (our estimates; the Queen Air's are not public)
-------------------------------------------------------
| item | mass | spanwise station |
|---|---|---|
| wing structure (both halves) | 330 kg (9.4 % of gross, light-twin statistics) | ∝ local chord |
| engine, nacelle, propeller | 2 × 300 kg | y = ±2.29 m (the JSBSim thruster stations) |
| fuel | 2 × 136 kg | y = ±2.03 m (the JSBSim tank stations) |
| fuselage, tail, payload | the remaining 2295 kg | y = 0 |

With these, z_f = −0.068 and the generalised mass Σ m φ² = 67.8 kg (per metre of tip deflection
squared); the stiffness is K = M_gen ω_n² for the chosen frequency.

Forcing and one-way coupling
----------------------------
The generalised force is the work of the wing's lift increments on the mode shape, by Munk's
reciprocity the gust angles weighted with the lifting-line loading of the mode shape
(:mod:`pipeline.airframe.planform`),

    Q(t) = q̄ S a_w [ P_φ Δα(t) + G_φ(t) / V ],    P_φ = ⟨φ, M1⟩ / ⟨1, M1⟩ = 0.246,

with a_w = 4.76 the wing's share of the lift slope, Δα the rigid-body angle-of-attack change from
trim (the manoeuvre, uniform over the span: atan2(w, u) of the flight's body velocities) and
G_φ = Σ_k μ_k w_k the mode-weighted gust over the strips (Küssner-lagged with unsteady lift). The
mode does not act back on the rigid body or on its own aerodynamics: the lift of the elastic
plunge velocity (aerodynamic damping) is folded into the damping ratio, which is therefore the
*total* in-flight damping of the mode. The fuselage's elastic motion z_f q is added to the truth
the instruments see: acceleration z_f q̈ at the accelerometer, body-axis velocity −z_f q̇ (z down)
at the vane.

Damping (:func:`derive_bending_damping`)
----------------------------------------
ζ = ζ_s + ζ_a. The aerodynamic part is the model's own: the plunge velocity φ q̇ changes the local
angle by −φ q̇/V, whose lifting-line generalised force −q̄ S a_w (⟨φ, Mφ⟩/⟨1, M1⟩) q̇/V is a
viscous damper (:meth:`BendingMode.aerodynamic_damping_ratio`, ζ_a,qs = 0.113 at 75 m/s, 580 m).
With unsteady lift the circulatory lift of a plunging section lags as Theodorsen's function says,
L = −2πρVb C(k) ḣ per unit span; the part in phase with the velocity, the damping, is Re C(k), so
ζ_a = ζ_a,qs · Re C(k) at the mode's reduced frequency k = π f_n c/V on the mean aerodynamic
chord (k = 0.517, Re C = 0.594 at 6.5 Hz, 75 m/s: ζ_a = 0.067). Neglected: the imaginary part
of C(k), an aerodynamic stiffness (+5 % on K, strip theory scaled to the lifting-line slope), and
the apparent mass πρb² per unit span (+7.7 % on M_gen); together they move f_n by −1 % (the
frequency is an input) and would lower ζ by about 6 % (0.068 instead of 0.072); and the 3-D
unsteady wake, for which the 2-D C(k) on the lifting line's slope stands in.

ζ_s, the structural damping, is a cited value, not derived: Fearnow (NACA, "Investigation of the
structural damping of a full-scale airplane wing", Feb. 1952) measured 0.002–0.006 of critical
in the fundamental bending mode of a full-scale metal wing, rising with amplitude (±0.05 to
±5 in); Fung ("An Introduction to the Theory of Aeroelasticity", 1955, appendix on the damping
coefficient) notes that the structural damping coefficient g = 2ζ is small for metal airplanes.
:data:`STRUCTURAL_DAMPING_RATIO` = 0.005 is the upper middle of Fearnow's range (the modal
amplitude here is millimetres to centimetres). Aerodynamics dominate: ζ = 0.072 at 580 m.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd
from scipy import signal

from pipeline.airframe import _checks
from pipeline.airframe.planform import WingPlanform, shape_weights, span_loading
from pipeline.airframe.unsteady import reduced_frequency, theodorsen_function

if TYPE_CHECKING:
    from matplotlib.figure import Figure

#: Structural damping ratio of the metal wing's first bending mode (module notes: Fearnow,
#: NACA 1952, measured 0.002–0.006 on a full-scale wing) [-].
STRUCTURAL_DAMPING_RATIO = 0.005

#: First root of cos β cosh β = −1 (uniform cantilever) [-].
CANTILEVER_BETA = 1.8751040687119611
_CANTILEVER_SIGMA = (np.cosh(CANTILEVER_BETA) + np.cos(CANTILEVER_BETA)) / (
    np.sinh(CANTILEVER_BETA) + np.sin(CANTILEVER_BETA)
)


def cantilever_shape(eta) -> np.ndarray:
    """First bending mode of a uniform cantilever, normalised to 1 at the tip.

    Parameters
    ----------
    eta : array_like
        Distance from the root over the length, 0 ≤ η ≤ 1 [-].

    Returns
    -------
    numpy.ndarray
        ψ(η) [-].
    """
    eta = _checks.finite_array("eta", eta)
    if np.any((eta < 0.0) | (eta > 1.0 + 1e-12)):
        raise ValueError("eta must lie in [0, 1]")
    x = CANTILEVER_BETA * eta
    raw = np.cosh(x) - np.cos(x) - _CANTILEVER_SIGMA * (np.sinh(x) - np.sin(x))
    tip = CANTILEVER_BETA
    return raw / (np.cosh(tip) - np.cos(tip) - _CANTILEVER_SIGMA * (np.sinh(tip) - np.sin(tip)))


@dataclass(frozen=True)
class BendingMode:
    """The wing's first symmetric bending mode with its mass model (module notes).

    Parameters
    ----------
    frequency_hz : float
        Natural frequency f_n [Hz].
    damping_ratio : float
        Total in-flight damping ratio ζ (structural and aerodynamic; the default is what
        :func:`derive_bending_damping` gives at 580 m, 75 m/s with unsteady lift) [-].
    planform : WingPlanform
        The wing [-].
    airplane_mass_kg : float
        Total mass M [kg].
    wing_structure_mass_kg : float
        Mass of both wing halves, distributed like the chord [kg].
    engine_mass_kg : float
        Mass of one engine with nacelle and propeller [kg].
    engine_y_m : float
        Spanwise station of the engines (±) [m].
    fuel_mass_kg : float
        Fuel in one wing [kg].
    fuel_y_m : float
        Spanwise station of the fuel (±) [m].
    """

    frequency_hz: float = 6.5
    damping_ratio: float = 0.072
    planform: WingPlanform = field(default_factory=WingPlanform)
    airplane_mass_kg: float = 3497.0
    wing_structure_mass_kg: float = 330.0
    engine_mass_kg: float = 300.0
    engine_y_m: float = 2.286
    fuel_mass_kg: float = 136.0
    fuel_y_m: float = 2.032

    def __post_init__(self):
        _checks.positive("frequency_hz", self.frequency_hz)
        _checks.fraction("damping_ratio", self.damping_ratio)
        if not isinstance(self.planform, WingPlanform):
            raise ValueError("planform must be a WingPlanform")
        _checks.positive("airplane_mass_kg", self.airplane_mass_kg)
        for name in ("wing_structure_mass_kg", "engine_mass_kg", "fuel_mass_kg"):
            _checks.non_negative(name, getattr(self, name))
        for name in ("engine_y_m", "fuel_y_m"):
            value = _checks.non_negative(name, getattr(self, name))
            if value > self.planform.semispan_m:
                raise ValueError(
                    f"{name} must lie within the semispan {self.planform.semispan_m:g} m"
                )
        if self.fuselage_mass_kg <= 0.0:
            raise ValueError("airplane_mass_kg must exceed the wing, engine and fuel masses")

    # -- mass model ---------------------------------------------------------------------------
    @property
    def fuselage_mass_kg(self) -> float:
        """Mass left at the fuselage (y = 0) [kg]."""
        return (
            self.airplane_mass_kg
            - self.wing_structure_mass_kg
            - 2.0 * self.engine_mass_kg
            - 2.0 * self.fuel_mass_kg
        )

    def _wing_integral(self, integrand) -> float:
        # ∫ m_wing(y) g(y) dy with m_wing ∝ chord, by Gauss–Legendre over the semispan (×2)
        nodes, weights = np.polynomial.legendre.leggauss(64)
        semispan = self.planform.semispan_m
        y = 0.5 * semispan * (nodes + 1.0)
        line_mass = self.wing_structure_mass_kg * self.planform.chord_m(y) / self.planform.area_m2
        return float(2.0 * 0.5 * semispan * np.sum(weights * line_mass * integrand(y)))

    def _bending_shape(self, y_m) -> np.ndarray:
        return cantilever_shape(np.abs(np.asarray(y_m, dtype=float)) / self.planform.semispan_m)

    @property
    def fuselage_displacement(self) -> float:
        """z_f: fuselage (and CG instrument) displacement per unit modal coordinate [-]."""
        moment = (
            self._wing_integral(self._bending_shape)
            + 2.0 * self.engine_mass_kg * float(self._bending_shape(self.engine_y_m))
            + 2.0 * self.fuel_mass_kg * float(self._bending_shape(self.fuel_y_m))
        )
        return -moment / self.airplane_mass_kg

    def shape(self, y_m) -> np.ndarray:
        """Mode shape φ(y) = ψ(2|y|/b) + z_f [-].

        Parameters
        ----------
        y_m : array_like
            Spanwise position, |y| ≤ b/2 [m].
        """
        y = _checks.finite_array("y_m", y_m)
        if np.any(np.abs(y) > self.planform.semispan_m * (1.0 + 1e-12)):
            raise ValueError(f"y_m must lie within the span ±{self.planform.semispan_m:g} m")
        return self._bending_shape(np.minimum(np.abs(y), self.planform.semispan_m)) + (
            self.fuselage_displacement
        )

    @property
    def generalised_mass_kg(self) -> float:
        """M_gen = ∫ m φ² (all masses) [kg]."""
        z_f = self.fuselage_displacement
        point = (
            2.0 * self.engine_mass_kg * (float(self._bending_shape(self.engine_y_m)) + z_f) ** 2
            + 2.0 * self.fuel_mass_kg * (float(self._bending_shape(self.fuel_y_m)) + z_f) ** 2
            + self.fuselage_mass_kg * z_f**2
        )
        return self._wing_integral(lambda y: (self._bending_shape(y) + z_f) ** 2) + point

    @property
    def momentum_residual_kg(self) -> float:
        """∫ m φ over all masses; zero for a free–free mode [kg]."""
        z_f = self.fuselage_displacement
        return (
            self._wing_integral(lambda y: self._bending_shape(y) + z_f)
            + 2.0 * self.engine_mass_kg * (float(self._bending_shape(self.engine_y_m)) + z_f)
            + 2.0 * self.fuel_mass_kg * (float(self._bending_shape(self.fuel_y_m)) + z_f)
            + self.fuselage_mass_kg * z_f
        )

    @property
    def stiffness_npm(self) -> float:
        """Generalised stiffness K = M_gen ω_n² [N/m]."""
        return self.generalised_mass_kg * (2.0 * np.pi * self.frequency_hz) ** 2

    @property
    def lift_participation(self) -> float:
        """P_φ = (1/S) ∫ c_ℓ φ dy: generalised force of a uniform unit lift coefficient [-]."""
        return float(shape_weights(self.planform, [0.0], self.shape)[0])

    def strip_weights(self, strip_y_m) -> np.ndarray:
        """μ_k = (1/S) ∫_strip c_ℓ φ dy of the gust strips (sum P_φ).

        Parameters
        ----------
        strip_y_m : array_like
            Strip centres (see :func:`pipeline.airframe.planform.strip_edges_m`) [m].
        """
        return shape_weights(self.planform, strip_y_m, self.shape)

    def aerodynamic_damping_ratio(
        self, dynamic_pressure_pa: float, tas_mps: float, wing_lift_slope_per_rad: float
    ) -> float:
        """Quasi-steady lifting-line aerodynamic damping ratio of the mode.

        Unsteady lift lowers it by Re C(k) (:func:`derive_bending_damping`).

        The plunge velocity φ q̇ changes the local angle by −φ q̇/V, whose generalised force is
        −q̄ S a_w (⟨φ, Mφ⟩/⟨1, M1⟩) q̇/V.

        Parameters
        ----------
        dynamic_pressure_pa : float
            q̄ = ½ρV² [Pa].
        tas_mps : float
            True airspeed V [m/s].
        wing_lift_slope_per_rad : float
            Lift slope a_w of the wing [1/rad].
        """
        q_bar = _checks.positive("dynamic_pressure_pa", dynamic_pressure_pa)
        tas = _checks.positive("tas_mps", tas_mps)
        slope = _checks.positive("wing_lift_slope_per_rad", wing_lift_slope_per_rad)
        semispan = self.planform.semispan_m
        nodes, weights = np.polynomial.legendre.leggauss(120)
        theta = 0.5 * np.pi * (nodes + 1.0)
        y = -semispan * np.cos(theta)
        jacobian = 0.5 * np.pi * semispan * np.sin(theta)
        own = span_loading(self.planform, self.shape).loading_m(y)
        uniform = span_loading(self.planform, np.ones_like).loading_m(y)
        ratio = np.sum(weights * jacobian * self.shape(y) * own) / np.sum(
            weights * jacobian * uniform
        )
        damping = q_bar * self.planform.area_m2 * slope * ratio / tas
        return float(damping / (2.0 * self.generalised_mass_kg * 2.0 * np.pi * self.frequency_hz))

    # -- response ---------------------------------------------------------------------------
    def modal_response(self, f_hz) -> np.ndarray:
        """Continuous modal receptance q/Q = 1/(M_gen(ω_n² − ω² + 2iζω_nω)) [m/N].

        Parameters
        ----------
        f_hz : array_like
            Frequency [Hz].
        """
        omega = 2.0 * np.pi * _checks.finite_array("f_hz", f_hz)
        natural = 2.0 * np.pi * self.frequency_hz
        return 1.0 / (
            self.generalised_mass_kg
            * (natural**2 - omega**2 + 2j * self.damping_ratio * natural * omega)
        )

    def _discrete_systems(self, dt_s: float):
        natural = 2.0 * np.pi * self.frequency_hz
        state = np.array([[0.0, 1.0], [-(natural**2), -2.0 * self.damping_ratio * natural]])
        force = np.array([[0.0], [1.0 / self.generalised_mass_kg]])
        a_d, b_d, c_d, d_d, _ = signal.cont2discrete(
            (state, force, np.eye(2), np.zeros((2, 1))), _checks.positive("dt_s", dt_s), "foh"
        )
        return [signal.ss2tf(a_d, b_d, c_d[i : i + 1], d_d[i : i + 1]) for i in range(2)]

    def discrete_modal_response(self, f_hz, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
        """Realised response of :func:`simulate_bending` to a sampled force: (q/Q, q̇/Q).

        Parameters
        ----------
        f_hz : array_like
            Frequency, below 1/(2 dt_s) [Hz].
        dt_s : float
            Time step [s].

        Returns
        -------
        tuple of numpy.ndarray
            Complex q/Q [m/N] and q̇/Q [m/(N s)].
        """
        f = _checks.finite_array("f_hz", f_hz)
        omega_dt = 2.0 * np.pi * f * _checks.positive("dt_s", dt_s)
        out = []
        for numerator, denominator in self._discrete_systems(dt_s):
            _, response = signal.freqz(numerator[0], denominator, worN=omega_dt.ravel())
            out.append(response.reshape(f.shape))
        return out[0], out[1]

    def to_pandas(self, n_points: int = 101) -> pd.DataFrame:
        """Mode shape across the span.

        Parameters
        ----------
        n_points : int
            Stations from tip to tip [-].

        Returns
        -------
        pandas.DataFrame
            ``y_m``, ``shape`` (φ), ``loading_m`` (lifting-line loading Mφ of a twist shaped
            like φ, whose strip integrals weight the gust) [m]; mass-model figures in ``attrs``.
        """
        if isinstance(n_points, bool) or not isinstance(n_points, int | np.integer) or n_points < 2:
            raise ValueError(f"n_points must be an integer >= 2; got {n_points!r}")
        y = np.linspace(-self.planform.semispan_m, self.planform.semispan_m, int(n_points))
        frame = pd.DataFrame(
            {
                "y_m": y,
                "shape": self.shape(y),
                "loading_m": span_loading(self.planform, self.shape).loading_m(y),
            }
        )
        frame.attrs.update(
            {
                "frequency_hz": self.frequency_hz,
                "damping_ratio": self.damping_ratio,
                "fuselage_displacement": self.fuselage_displacement,
                "generalised_mass_kg": self.generalised_mass_kg,
                "stiffness_npm": self.stiffness_npm,
                "lift_participation": self.lift_participation,
                "fuselage_mass_kg": self.fuselage_mass_kg,
            }
        )
        return frame

    def plot(self) -> Figure:
        """Mode shape φ(y) with the fuselage displacement marked.

        Returns
        -------
        matplotlib.figure.Figure
            The figure (not shown).
        """
        from matplotlib.figure import Figure

        table = self.to_pandas()
        figure = Figure(figsize=(7, 3))
        axes = figure.add_subplot()
        axes.plot(table["y_m"], table["shape"], label="φ(y)")
        axes.axhline(self.fuselage_displacement, color="0.5", linewidth=0.8, label="fuselage z_f")
        axes.set_xlabel("spanwise position y [m]")
        axes.set_ylabel("displacement per unit q [-]")
        axes.set_title(
            f"first wing bending {self.frequency_hz:g} Hz, ζ = {self.damping_ratio:g}, "
            f"M_gen = {self.generalised_mass_kg:.1f} kg"
        )
        axes.legend(fontsize="small")
        return figure


@dataclass(frozen=True)
class BendingDamping:
    """The parts of the bending mode's in-flight damping ratio (module notes).

    Attributes
    ----------
    structural : float
        ζ_s, cited (:data:`STRUCTURAL_DAMPING_RATIO` unless given) [-].
    aerodynamic_quasi_steady : float
        ζ_a,qs of the lifting line at the flight condition [-].
    reduced_frequency : float
        k = π f_n c / V on the mean aerodynamic chord [-].
    unsteady_factor : float
        Re C(k) with unsteady lift, 1 without [-].
    unsteady : bool
        Whether the unsteady (Theodorsen) factor was applied [-].
    air_density_kgpm3 : float
        ρ of the flight condition [kg/m³].
    tas_mps : float
        True airspeed [m/s].
    frequency_hz : float
        f_n [Hz].
    """

    structural: float
    aerodynamic_quasi_steady: float
    reduced_frequency: float
    unsteady_factor: float
    unsteady: bool
    air_density_kgpm3: float
    tas_mps: float
    frequency_hz: float

    @property
    def aerodynamic(self) -> float:
        """ζ_a = ζ_a,qs · unsteady factor [-]."""
        return self.aerodynamic_quasi_steady * self.unsteady_factor

    @property
    def total(self) -> float:
        """ζ = ζ_s + ζ_a [-]."""
        return self.structural + self.aerodynamic

    @property
    def half_power_width_hz(self) -> float:
        """Half-power width 2 ζ f_n of the modal peak [Hz]."""
        return 2.0 * self.total * self.frequency_hz

    def to_dict(self) -> dict:
        """Plain dict for ``summary.json``."""
        return {
            "structural": self.structural,
            "aerodynamic_quasi_steady": self.aerodynamic_quasi_steady,
            "reduced_frequency": self.reduced_frequency,
            "unsteady_factor": self.unsteady_factor,
            "unsteady": self.unsteady,
            "aerodynamic": self.aerodynamic,
            "total": self.total,
            "half_power_width_hz": self.half_power_width_hz,
            "air_density_kgpm3": self.air_density_kgpm3,
            "tas_mps": self.tas_mps,
            "structural_source": "Fearnow, NACA 1952 (full-scale wing, 0.002-0.006)",
        }


def derive_bending_damping(
    mode: BendingMode,
    air_density_kgpm3: float,
    tas_mps: float,
    chord_m: float,
    wing_lift_slope_per_rad: float = 4.76,
    unsteady: bool = True,
    structural: float = STRUCTURAL_DAMPING_RATIO,
) -> BendingDamping:
    """Total in-flight damping ζ = ζ_s + ζ_a,qs · Re C(k) of the mode at a flight condition.

    Parameters
    ----------
    mode : BendingMode
        The mode (its shape, mass model and frequency; its own damping is not used) [-].
    air_density_kgpm3 : float
        Air density ρ [kg/m³].
    tas_mps : float
        True airspeed V [m/s].
    chord_m : float
        Chord of the reduced frequency (the mean aerodynamic chord) [m].
    wing_lift_slope_per_rad : float
        Lift slope a_w of the wing [1/rad].
    unsteady : bool
        Apply Theodorsen's Re C(k) (the model's unsteady lift is on) [-].
    structural : float
        Structural damping ratio ζ_s [-].

    Returns
    -------
    BendingDamping
    """
    if not isinstance(mode, BendingMode):
        raise ValueError("mode must be a BendingMode")
    density = _checks.positive("air_density_kgpm3", air_density_kgpm3)
    tas = _checks.positive("tas_mps", tas_mps)
    _checks.flag("unsteady", unsteady)
    zeta_s = _checks.non_negative("structural", structural)
    if zeta_s >= 1.0:
        raise ValueError(f"structural must be < 1; got {structural!r}")
    quasi_steady = mode.aerodynamic_damping_ratio(
        0.5 * density * tas * tas, tas, wing_lift_slope_per_rad
    )
    k = float(reduced_frequency(mode.frequency_hz, tas, chord_m))
    factor = float(np.real(theodorsen_function(k))) if unsteady else 1.0
    return BendingDamping(
        structural=zeta_s,
        aerodynamic_quasi_steady=quasi_steady,
        reduced_frequency=k,
        unsteady_factor=factor,
        unsteady=bool(unsteady),
        air_density_kgpm3=density,
        tas_mps=tas,
        frequency_hz=mode.frequency_hz,
    )


def modal_force_n(
    mode: BendingMode,
    alpha_motion_rad,
    modal_gust_mps,
    dynamic_pressure_pa: float,
    tas_mps: float,
    wing_lift_slope_per_rad: float = 4.76,
) -> np.ndarray:
    """Generalised force Q = q̄ S a_w [P_φ Δα + G_φ/V] of the wing's lift on the mode.

    Parameters
    ----------
    mode : BendingMode
        The mode [-].
    alpha_motion_rad : array_like
        Rigid-body angle-of-attack change from trim, without the gust [rad].
    modal_gust_mps : array_like
        Mode-weighted gust G_φ = Σ μ_k w_k (see :class:`pipeline.airframe.AirframeGusts`) [m/s].
    dynamic_pressure_pa : float
        q̄ [Pa].
    tas_mps : float
        True airspeed V [m/s].
    wing_lift_slope_per_rad : float
        Lift slope a_w of the wing [1/rad].

    Returns
    -------
    numpy.ndarray
        Q [N].
    """
    if not isinstance(mode, BendingMode):
        raise ValueError("mode must be a BendingMode")
    alpha = _checks.finite_array("alpha_motion_rad", alpha_motion_rad, ndim=(1,))
    gust = _checks.finite_array("modal_gust_mps", modal_gust_mps, ndim=(1,))
    if alpha.shape != gust.shape:
        raise ValueError("alpha_motion_rad and modal_gust_mps must have the same length")
    q_bar = _checks.positive("dynamic_pressure_pa", dynamic_pressure_pa)
    tas = _checks.positive("tas_mps", tas_mps)
    slope = _checks.positive("wing_lift_slope_per_rad", wing_lift_slope_per_rad)
    return q_bar * mode.planform.area_m2 * slope * (mode.lift_participation * alpha + gust / tas)


@dataclass(frozen=True, eq=False)
class BendingResponse:
    """Response of the bending mode to a force history, and its effect at the fuselage.

    Attributes
    ----------
    dt_s : float
        Time step [s].
    modal_m : numpy.ndarray
        Modal coordinate q (tip deflection relative to the fuselage, positive up) [m].
    modal_velocity_mps : numpy.ndarray
        q̇ [m/s].
    modal_acceleration_mps2 : numpy.ndarray
        q̈ [m/s²].
    accel_up_mps2 : numpy.ndarray
        Elastic acceleration of the fuselage (at the accelerometer) z_f q̈, positive up [m/s²].
    w_body_mps : numpy.ndarray
        Elastic body-axis vertical velocity of the fuselage −z_f q̇ (z down) [m/s].
    """

    dt_s: float
    modal_m: np.ndarray
    modal_velocity_mps: np.ndarray
    modal_acceleration_mps2: np.ndarray
    accel_up_mps2: np.ndarray
    w_body_mps: np.ndarray

    def to_pandas(self) -> pd.DataFrame:
        """Time histories.

        Returns
        -------
        pandas.DataFrame
            ``t_s`` from 0 and one column per attribute array [SI].
        """
        return pd.DataFrame(
            {
                "t_s": np.arange(self.modal_m.size) * self.dt_s,
                "modal_m": self.modal_m,
                "modal_velocity_mps": self.modal_velocity_mps,
                "modal_acceleration_mps2": self.modal_acceleration_mps2,
                "accel_up_mps2": self.accel_up_mps2,
                "w_body_mps": self.w_body_mps,
            }
        )

    def plot(self) -> Figure:
        """Modal coordinate and fuselage acceleration against time.

        Returns
        -------
        matplotlib.figure.Figure
            The figure (not shown).
        """
        from matplotlib.figure import Figure

        table = self.to_pandas()
        figure = Figure(figsize=(9, 4))
        top, bottom = figure.subplots(2, 1, sharex=True)
        top.plot(table["t_s"], table["modal_m"] * 1e3, linewidth=0.7)
        top.set_ylabel("tip deflection q [mm]")
        bottom.plot(table["t_s"], table["accel_up_mps2"], linewidth=0.7)
        bottom.set_ylabel("fuselage elastic accel [m/s²]")
        bottom.set_xlabel("t [s]")
        return figure


def simulate_bending(mode: BendingMode, modal_force_n, dt_s: float) -> BendingResponse:
    """Integrate M_gen(q̈ + 2ζω_n q̇ + ω_n² q) = Q(t) exactly for a piecewise-linear force.

    Starts in static equilibrium with the first force sample (q = Q₀/K, q̇ = 0).

    Parameters
    ----------
    mode : BendingMode
        The mode [-].
    modal_force_n : array_like
        Generalised force Q at each time step, e.g. from :func:`modal_force_n` [N].
    dt_s : float
        Time step [s].

    Returns
    -------
    BendingResponse
        q, q̇, q̈ and the fuselage's elastic acceleration and body-axis velocity.
    """
    if not isinstance(mode, BendingMode):
        raise ValueError("mode must be a BendingMode")
    force = _checks.finite_array("modal_force_n", modal_force_n, ndim=(1,))
    if force.size < 1:
        raise ValueError("modal_force_n must hold at least one sample")
    dt = _checks.positive("dt_s", dt_s)
    histories = []
    for numerator, denominator in mode._discrete_systems(dt):
        numerator = numerator[0]
        initial = signal.lfilter_zi(numerator, denominator) * force[0]
        histories.append(signal.lfilter(numerator, denominator, force, zi=initial)[0])
    modal, velocity = histories
    natural = 2.0 * np.pi * mode.frequency_hz
    acceleration = (
        force / mode.generalised_mass_kg
        - 2.0 * mode.damping_ratio * natural * velocity
        - natural**2 * modal
    )
    z_f = mode.fuselage_displacement
    return BendingResponse(
        dt_s=dt,
        modal_m=modal,
        modal_velocity_mps=velocity,
        modal_acceleration_mps2=acceleration,
        accel_up_mps2=z_f * acceleration,
        w_body_mps=-z_f * velocity,
    )
