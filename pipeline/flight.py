"""The flight stage: JSBSim loads the aircraft, trims it and flies it through a given gust history.

This is the only module that imports :mod:`jsbsim`. Everything JSBSim-specific lives here: property
names, imperial units (converted once, in :data:`RECORDED_PROPERTIES`), the trim procedure and the
stepping loop. The stage's inputs and outputs are plain numpy arrays and pandas DataFrames in SI
units.

Trim
----
JSBSim's built-in trim fails for piston engines with constant-speed propellers (it steps the
engine with 0.5 s steps, the governor goes unstable and a throttle-0 probe kills the engine). We
therefore freeze the rigid body (``simulation/models/FGPropagate/enabled = 0``), let engine,
governor and controls run in real frames, and solve u̇ = ẇ = q̇ = 0 for (α, throttle, elevator)
with :func:`scipy.optimize.root`. The propellers turn in opposite senses, so the lateral residuals
(v̇, ṗ, ṙ) vanish by symmetry; they are reported too.

Acceleration
------------
``accel_up_true_mps2`` is the CG's kinematic acceleration along the body −z axis, computed in the
current frame from ``forces/fbz-total-lbs / mass + g·cosθ·cosφ`` (JSBSim's ``accelerations/Nz`` is
one frame late), as an increment from trim: ≈ 0 in steady level flight, positive up.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from array import array
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from importlib import util as import_util
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

import pipeline.data as package_data

if TYPE_CHECKING:
    import jsbsim
    import pandas as pd

# jsbsim, pandas and scipy are imported where a flight needs them, so that checking a scenario's
# aircraft (``gustpipe validate``) starts at once.

FT_M = 0.3048
LBF_N = 4.4482216152605
SLUG_KG = 14.593902937
G0_MPS2 = 9.80665
HP_W = 745.69987


class FlightError(RuntimeError):
    """A failure while flying: trim not converged, engine stopped, divergence or stall."""


class AircraftNotFoundError(ValueError):
    """A model folder, its model file, or an engine or thruster file it names is missing."""


@dataclass(frozen=True)
class Stations:
    """Along-track stations of the airplane, positive forward of the CG [m].

    Parameters
    ----------
    vane_m : float
        Nose-boom vane tip ahead of the CG [m] (TR-89 eq. 1: l = 4.46 m).
    wing_ac_m : float
        Wing aerodynamic centre relative to the CG [m] (negative: behind).
    tail_m : float
        Horizontal-tail aerodynamic centre relative to the CG [m] (negative: behind).
    span_m : float
        Wing span, over which a 2-D gust field is sampled in strips [m].
    """

    vane_m: float = 4.46
    wing_ac_m: float = -0.17
    tail_m: float = -5.5
    span_m: float = 13.98


#: Stations of the models shipped in ``aircraft/`` (documented in each model file's header).
STATIONS = {"queenair_b65": Stations()}


@dataclass(frozen=True)
class FlightCondition:
    """Straight and level flight condition to trim for.

    Parameters
    ----------
    altitude_m : float
        Altitude above sea level [m].
    tas_mps : float
        True airspeed [m/s].
    engine_rpm : float
        Engine (crankshaft) speed held by the propeller governors [rpm].
    """

    altitude_m: float
    tas_mps: float
    engine_rpm: float = 2750.0


@dataclass(frozen=True)
class TrimResult:
    """Result of the straight-and-level trim.

    Attributes are SI with unit suffixes; ``residual_*`` are the body accelerations left at the
    solution (translational [m/s²], angular [rad/s²]).
    """

    alpha_rad: float
    theta_rad: float
    throttle: float
    elevator_norm: float
    elevator_rad: float
    engine_rpm: float
    thrust_n: float
    shaft_power_w: float
    manifold_pressure_pa: float
    blade_angle_deg: float
    air_density_kgpm3: float
    mass_kg: float
    residual_udot_mps2: float
    residual_vdot_mps2: float
    residual_wdot_mps2: float
    residual_pdot_radps2: float
    residual_qdot_radps2: float
    residual_rdot_radps2: float
    iterations: int
    converged: bool

    def to_dict(self) -> dict:
        """Plain dict for ``summary.json``."""
        return {k: (float(v) if isinstance(v, float) else v) for k, v in asdict(self).items()}


@dataclass(frozen=True)
class GustInput:
    """Gust history fed to JSBSim, one value per simulation step.

    Parameters
    ----------
    w_wing_up_mps : numpy.ndarray
        Vertical gust JSBSim applies at the CG, positive up [m/s]: the gust of the wing's
        aerodynamic centre (written to ``atmosphere/gust-down-fps`` with the sign flipped).
    hooks : Mapping[str, numpy.ndarray]
        Optional per-step values of the model's gust hooks, by hook name: ``wing_alpha_correction_rad``,
        ``tail_alpha_correction_rad``, ``alphadot_rad_s``, ``roll_moment_coefficient`` (see the
        aircraft file's header).
    """

    w_wing_up_mps: np.ndarray
    hooks: Mapping[str, np.ndarray] = field(default_factory=dict)


#: Gust hooks of the project's aircraft: scenario-facing name -> JSBSim property.
GUST_HOOK_PROPERTIES = {
    "wing_alpha_correction_rad": "gust/wing-alpha-correction-rad",
    "tail_alpha_correction_rad": "gust/tail-alpha-correction-rad",
    "alphadot_rad_s": "gust/alphadot-rad_sec",
    "roll_moment_coefficient": "gust/roll-moment-coefficient",
}

#: Properties read every step, the ones the instruments need at the full rate:
#: (column, JSBSim property, factor to SI).
FAST_PROPERTIES = (
    ("u_body_mps", "velocities/u-fps", FT_M),
    ("w_body_mps", "velocities/w-fps", FT_M),
    ("q_true_radps", "velocities/q-rad_sec", 1.0),
    ("theta_true_rad", "attitude/theta-rad", 1.0),
    ("fbz_n", "forces/fbz-total-lbs", LBF_N),
)
#: Slowly varying states read every ``slow_every`` steps and interpolated linearly in between
#: (reading a property costs about a third of a JSBSim step; these do not need every step).
SLOW_PROPERTIES = (
    ("v_body_mps", "velocities/v-fps", FT_M),
    ("p_radps", "velocities/p-rad_sec", 1.0),
    ("r_radps", "velocities/r-rad_sec", 1.0),
    ("phi_rad", "attitude/phi-rad", 1.0),
    ("altitude_m", "position/h-sl-ft", FT_M),
)
RECORDED_PROPERTIES = FAST_PROPERTIES + SLOW_PROPERTIES
#: Columns of the truth frame returned by :meth:`Airplane.fly`, in order (after ``t_s``).
TRUTH_COLUMNS = (
    "altitude_m",
    "tas_mps",
    "u_body_mps",
    "v_body_mps",
    "w_body_mps",
    "alpha_true_rad",
    "theta_true_rad",
    "phi_rad",
    "p_radps",
    "q_true_radps",
    "r_radps",
    "accel_up_true_mps2",
    "climb_rate_mps",
    "engine_rpm",
)
#: Read once per divergence check, not every step (engine speed changes slowly).
ENGINE_RPM_PROPERTY = "propulsion/engine[0]/engine-rpm"


def jsbsim_version() -> str:
    """Version of the JSBSim library the flight stage runs."""
    import jsbsim

    return jsbsim.__version__


def air_relative(states: Mapping[str, np.ndarray], w_gust_up_mps: np.ndarray):
    """Angle of attack and true airspeed from body velocity and a vertical gust.

    JSBSim forms the air-relative body velocity as uvw − T_l2b·wind with the wind
    (0, 0, −w_gust_up) in the local NED frame; the third column of T_l2b is
    (−sin θ, sin φ cos θ, cos φ cos θ).

    Parameters
    ----------
    states : Mapping[str, numpy.ndarray]
        ``u_body_mps``, ``v_body_mps``, ``w_body_mps`` [m/s], ``theta_true_rad``, ``phi_rad`` [rad].
    w_gust_up_mps : numpy.ndarray
        Vertical gust applied, positive up [m/s].

    Returns
    -------
    tuple of numpy.ndarray
        Angle of attack [rad] and true airspeed [m/s].
    """
    theta, phi = states["theta_true_rad"], states["phi_rad"]
    gust_down = -np.asarray(w_gust_up_mps, dtype=float)
    u = states["u_body_mps"] + np.sin(theta) * gust_down
    v = states["v_body_mps"] - np.sin(phi) * np.cos(theta) * gust_down
    w = states["w_body_mps"] - np.cos(phi) * np.cos(theta) * gust_down
    return np.arctan2(w, u), np.sqrt(u * u + v * v + w * w)


def climb_rate(states: Mapping[str, np.ndarray]) -> np.ndarray:
    """Earth vertical velocity, positive up [m/s], from the earth-relative body velocity.

    Parameters
    ----------
    states : Mapping[str, numpy.ndarray]
        ``u_body_mps``, ``v_body_mps``, ``w_body_mps`` [m/s], ``theta_true_rad``, ``phi_rad`` [rad].
    """
    theta, phi = states["theta_true_rad"], states["phi_rad"]
    return (
        states["u_body_mps"] * np.sin(theta)
        - states["v_body_mps"] * np.sin(phi) * np.cos(theta)
        - states["w_body_mps"] * np.cos(phi) * np.cos(theta)
    )


def jsbsim_root() -> Path:
    """JSBSim's data folder (its ``aircraft/``, ``engine/``, ``systems/``), beside the module.

    :func:`jsbsim.get_default_root_dir` looks only in the interpreter's own site-packages, so it
    misses a jsbsim imported from anywhere else (``PYTHONPATH``, ``pip install --target``, an
    environment linked to another); the jsbsim wheel keeps its data next to the module.
    """
    module = import_util.find_spec("jsbsim")  # where it lives, without importing it
    if module is not None and module.origin is not None:
        beside = Path(module.origin).resolve().parent
        if (beside / "aircraft").is_dir():
            return beside
    import jsbsim

    return Path(jsbsim.get_default_root_dir())


def _set_up_exec(aircraft: str, dt_s: float, aircraft_root: Path) -> jsbsim.FGFDMExec:
    import jsbsim

    check_model_files(Path(aircraft_root) / aircraft)
    # JSBSim's banner and load messages go to stdout unless its (static) debug level is 0
    jsbsim.FGJSBBase().debug_lvl = 0
    fdm = jsbsim.FGFDMExec(str(jsbsim_root()))
    fdm.set_debug_level(0)
    fdm.set_aircraft_path(str(aircraft_root))
    fdm.set_dt(dt_s)  # before load_model: FCS frame counts are fixed at load time
    if not fdm.load_model(aircraft):
        raise FlightError(f"JSBSim could not load aircraft '{aircraft}'")
    return fdm


def _propeller_governor(aircraft_root: Path, aircraft: str) -> tuple[float, float, float]:
    """(min, max) governed propeller rpm and gear ratio of the first engine's propeller.

    JSBSim's governor targets propeller rpm = min + (max − min)·advance; the engine turns
    gear-ratio times faster. These numbers live only in the propeller file, so read them there.
    """
    _, prop = _engine_definition_files(Path(aircraft_root) / aircraft)
    if prop is None:
        raise FlightError(f"aircraft '{aircraft}' has no propeller: engine_rpm cannot be governed")
    return (
        _xml_number(prop, "minrpm", 0.0),
        _xml_number(prop, "maxrpm", 0.0),
        _xml_number(prop, "gearratio", 1.0),
    )


class Airplane:
    """One JSBSim instance of an aircraft, trimmed at a flight condition.

    Parameters
    ----------
    aircraft : str
        Folder name under ``aircraft_root`` (e.g. ``"queenair_b65"``).
    condition : FlightCondition
        Flight condition to trim for.
    sim_rate_hz : float
        Fixed simulation rate [Hz] (≥ 100).
    aircraft_root : pathlib.Path, optional
        Folder holding the aircraft folders; default the project's
        (:func:`pipeline.data.aircraft_root`).
    """

    #: Settling time of engines and governor before the first trim evaluation [s].
    ENGINE_SETTLE_S = 5.0
    #: Frames run after each change of α or elevator in the trim (FCS and α̇ update) [-].
    INNER_FRAMES = 3
    #: Angle of attack treated as the stall, in trim and in flight [rad].
    STALL_ALPHA_RAD = 0.26
    #: Longest time given to engine and governor to settle after a throttle change [s].
    MAX_ENGINE_SETTLE_S = 20.0

    def __init__(
        self,
        aircraft: str,
        condition: FlightCondition,
        sim_rate_hz: float = 200.0,
        aircraft_root: Path | None = None,
    ) -> None:
        if sim_rate_hz < 100:
            raise ValueError(f"sim_rate_hz: must be >= 100, got {sim_rate_hz}")
        self.aircraft = aircraft
        self.condition = condition
        self.dt_s = 1.0 / sim_rate_hz
        self.aircraft_root = (
            Path(aircraft_root) if aircraft_root is not None else package_data.aircraft_root()
        )
        self.fdm = _set_up_exec(aircraft, self.dt_s, self.aircraft_root)
        self._pm = self.fdm.get_property_manager()
        self._n_engines = self.fdm.get_propulsion().get_num_engines()
        self.trim_result: TrimResult | None = None

    def integrator_codes(self) -> dict[str, int]:
        """JSBSim's integrator codes for translational rates, rotational rates and attitude."""
        fdm = self.fdm
        return {
            "translational_rate": int(fdm["simulation/integrator/rate/translational"]),
            "rotational_rate": int(fdm["simulation/integrator/rate/rotational"]),
            "rotational_position": int(fdm["simulation/integrator/position/rotational"]),
        }

    def reference_geometry(self) -> dict[str, float]:
        """Wing area [m²], span [m] and mean chord [m] as JSBSim loaded them."""
        fdm = self.fdm
        return {
            "wing_area_m2": fdm["metrics/Sw-sqft"] * FT_M**2,
            "span_m": fdm["metrics/bw-ft"] * FT_M,
            "chord_m": fdm["metrics/cbarw-ft"] * FT_M,
        }

    # -- helpers ------------------------------------------------------------------------------
    def node(self, name: str):
        """JSBSim property node; a misspelled name is an error, never a new property.

        Parameters
        ----------
        name : str
            Property path, e.g. ``"velocities/q-rad_sec"``.
        """
        if not self._pm.hasNode(name):
            raise KeyError(f"JSBSim property '{name}' does not exist in model '{self.aircraft}'")
        return self._pm.get_node(name, False)

    def _set_state(self, alpha_rad: float) -> None:
        fdm = self.fdm
        fdm["ic/h-sl-ft"] = self.condition.altitude_m / FT_M
        fdm["ic/vt-fps"] = self.condition.tas_mps / FT_M
        fdm["ic/alpha-rad"] = alpha_rad
        fdm["ic/beta-rad"] = 0.0
        fdm["ic/gamma-rad"] = 0.0
        fdm["ic/phi-rad"] = 0.0
        fdm["ic/psi-true-rad"] = 0.0
        fdm["ic/p-rad_sec"] = 0.0
        fdm["ic/q-rad_sec"] = 0.0
        fdm["ic/r-rad_sec"] = 0.0
        fdm.run_ic()

    def _set_controls(self, throttle: float, elevator_norm: float) -> None:
        fdm = self.fdm
        for i in range(self._n_engines):
            fdm[f"fcs/throttle-cmd-norm[{i}]"] = throttle
        fdm["fcs/elevator-cmd-norm"] = elevator_norm
        fdm["fcs/aileron-cmd-norm"] = 0.0
        fdm["fcs/rudder-cmd-norm"] = 0.0

    def _settle_engine(self, tolerance_rpm: float = 1e-7) -> None:
        """Run frozen frames until every engine's speed stops changing (governor settled)."""
        fdm = self.fdm
        names = [f"propulsion/engine[{i}]/engine-rpm" for i in range(self._n_engines)]
        previous = [fdm[n] for n in names]
        block = max(1, int(round(0.1 / self.dt_s)))
        for _ in range(int(self.MAX_ENGINE_SETTLE_S / (block * self.dt_s))):
            for _ in range(block):
                fdm.run()
            current = [fdm[n] for n in names]
            if max(abs(a - b) for a, b in zip(current, previous, strict=True)) < tolerance_rpm:
                return
            previous = current

    def _run_frames(self, seconds: float) -> None:
        run = self.fdm.run
        for _ in range(int(round(seconds / self.dt_s))):
            run()

    def _accel_down_now(self) -> float:
        fdm = self.fdm
        mass_kg = fdm["inertia/mass-slugs"] * SLUG_KG
        gravity = (
            fdm["accelerations/gravity-ft_sec2"]
            * FT_M
            * math.cos(fdm["attitude/theta-rad"])
            * math.cos(fdm["attitude/phi-rad"])
        )
        return fdm["forces/fbz-total-lbs"] * LBF_N / mass_kg + gravity

    def body_accelerations(self) -> np.ndarray:
        """Body accelerations (u̇, v̇, ẇ [m/s²], ṗ, q̇, ṙ [rad/s²]) of the current frame."""
        fdm = self.fdm
        return np.array(
            [
                fdm["accelerations/udot-ft_sec2"] * FT_M,
                fdm["accelerations/vdot-ft_sec2"] * FT_M,
                fdm["accelerations/wdot-ft_sec2"] * FT_M,
                fdm["accelerations/pdot-rad_sec2"],
                fdm["accelerations/qdot-rad_sec2"],
                fdm["accelerations/rdot-rad_sec2"],
            ]
        )

    # -- trim ---------------------------------------------------------------------------------
    def trim(self, known: TrimResult | None = None) -> TrimResult:
        """Trim straight and level at the condition; raise :class:`FlightError` if it fails.

        Parameters
        ----------
        known : TrimResult, optional
            The solution of another instance of the same model at the same condition and rate
            (the flown airplane's, for the reference's second instance): its angle of attack,
            throttle and elevator are taken without the search, then evaluated and checked as a
            solved trim is (the engine settled at that throttle; the residuals must pass). The
            state equals the solved one to the engine's settling tolerance (1e-7 rpm). None:
            solve [-].

        Returns
        -------
        TrimResult
            Trim values and the residual body accelerations at the solution.
        """
        if self.trim_result is not None:
            return self.trim_result  # trimmed already: a second solve would restart the engines
        if known is not None and not isinstance(known, TrimResult):
            raise ValueError(f"known: expected a TrimResult or None, got {type(known).__name__}")

        fdm = self.fdm
        c = self.condition
        rpm_min, rpm_max, gear = _propeller_governor(self.aircraft_root, self.aircraft)
        prop_rpm = c.engine_rpm / gear
        if not rpm_min <= prop_rpm <= rpm_max:
            raise FlightError(
                f"engine_rpm {c.engine_rpm:g} needs propeller {prop_rpm:.0f} rpm, outside the "
                f"governor range {rpm_min:.0f}-{rpm_max:.0f} rpm"
            )
        advance = (prop_rpm - rpm_min) / (rpm_max - rpm_min)
        self.node("simulation/models/FGPropagate/enabled").set_double_value(0.0)
        fdm["propulsion/fuel_freeze"] = 1
        fdm["propulsion/set-running"] = -1  # before run_ic: afterwards it is ignored
        alpha0, throttle0, elevator0 = 0.04, 0.7, -0.1
        self._set_state(alpha0)
        for i in range(self._n_engines):
            fdm[f"fcs/mixture-cmd-norm[{i}]"] = 1.0  # after set-running, which overwrites it
            fdm[f"fcs/advance-cmd-norm[{i}]"] = advance
        self._set_controls(throttle0, elevator0)
        self._run_frames(self.ENGINE_SETTLE_S)
        if known is None:
            alpha, elevator, throttle, converged, evaluations = self._solve_trim(
                alpha0, elevator0
            )
        else:
            alpha, elevator, throttle = known.alpha_rad, known.elevator_norm, known.throttle
            converged, evaluations = known.converged, 0
        return self._final_trim(alpha, elevator, throttle, converged, evaluations)

    def _solve_trim(self, alpha0: float, elevator0: float):
        from scipy import optimize

        c = self.condition
        # Nested solve. The engine state depends on the throttle alone (α changes the propeller's
        # advance ratio by cos α, negligibly), so the outer 1-D root finder moves the throttle
        # and lets engine and governor settle; the inner one solves ẇ = q̇ = 0 over (α, elevator),
        # where a few frames suffice (FCS and JSBSim's α̇ update).
        inner_guess = np.array([alpha0, elevator0])
        evaluations = 0

        def inner(throttle: float) -> tuple[np.ndarray, float]:
            nonlocal inner_guess, evaluations
            self._set_controls(throttle, inner_guess[1])
            self._settle_engine()

            def residual(x: np.ndarray) -> np.ndarray:
                nonlocal evaluations
                evaluations += 1
                self._set_state(x[0])
                self._set_controls(throttle, x[1])
                self._run_frames(self.INNER_FRAMES * self.dt_s)
                acc = self.body_accelerations()
                return np.array([acc[2], acc[4] * 10.0])  # scale q̇ [rad/s²] to ẇ [m/s²]

            solution = optimize.root(residual, inner_guess, method="hybr", options={"xtol": 1e-12})
            inner_guess = solution.x
            self._set_state(inner_guess[0])
            self._set_controls(throttle, inner_guess[1])
            self._run_frames(self.INNER_FRAMES * self.dt_s)
            return solution.x, self.body_accelerations()[0]

        def udot(throttle: float) -> float:
            return inner(throttle)[1]

        low, high = 0.02, 1.0
        udot_high = udot(high)
        if not abs(inner_guess[0]) < self.STALL_ALPHA_RAD:
            raise FlightError(
                f"trim failed at {c.altitude_m:g} m, {c.tas_mps:g} m/s: level flight needs an "
                f"angle of attack of {np.degrees(inner_guess[0]):.0f} deg, beyond the stall "
                f"({np.degrees(self.STALL_ALPHA_RAD):.0f} deg)"
            )
        if udot_high < 0:
            raise FlightError(
                f"trim failed at {c.altitude_m:g} m, {c.tas_mps:g} m/s: full throttle leaves "
                f"udot {udot_high:.2f} m/s² (not enough power)"
            )
        udot_low = udot(low)
        if udot_low > 0:
            raise FlightError(
                f"trim failed at {c.altitude_m:g} m, {c.tas_mps:g} m/s: idle throttle still "
                f"accelerates (udot {udot_low:.2f} m/s²)"
            )
        throttle, outer = optimize.brentq(udot, low, high, xtol=1e-10, full_output=True)
        (alpha, elevator), _ = inner(throttle)
        return alpha, elevator, throttle, outer.converged, evaluations

    def _final_trim(self, alpha, elevator, throttle, converged: bool, evaluations: int):
        fdm = self.fdm
        c = self.condition
        # final evaluation at the solution, the engine fully settled
        self._set_state(alpha)
        self._set_controls(throttle, elevator)
        self._settle_engine()
        self._run_frames(self.INNER_FRAMES * self.dt_s)
        acc = self.body_accelerations()
        rpm = fdm["propulsion/engine[0]/engine-rpm"]
        self._trim_accel_down_mps2 = self._accel_down_now()
        result = TrimResult(
            alpha_rad=float(alpha),
            theta_rad=float(fdm["attitude/theta-rad"]),
            throttle=float(throttle),
            elevator_norm=float(elevator),
            elevator_rad=float(fdm["fcs/elevator-pos-rad"]),
            engine_rpm=float(rpm),
            thrust_n=float(
                sum(fdm[f"propulsion/engine[{i}]/thrust-lbs"] for i in range(self._n_engines))
                * LBF_N
            ),
            shaft_power_w=float(
                sum(fdm[f"propulsion/engine[{i}]/power-hp"] for i in range(self._n_engines)) * HP_W
            ),
            manifold_pressure_pa=float(fdm["propulsion/engine[0]/map-pa"]),
            blade_angle_deg=float(fdm["propulsion/engine[0]/blade-angle"]),
            air_density_kgpm3=float(fdm["atmosphere/rho-slugs_ft3"] * SLUG_KG / FT_M**3),
            mass_kg=float(fdm["inertia/mass-slugs"] * SLUG_KG),
            residual_udot_mps2=float(acc[0]),
            residual_vdot_mps2=float(acc[1]),
            residual_wdot_mps2=float(acc[2]),
            residual_pdot_radps2=float(acc[3]),
            residual_qdot_radps2=float(acc[4]),
            residual_rdot_radps2=float(acc[5]),
            iterations=int(evaluations),
            converged=bool(converged),
        )
        problems = []
        if not 0.0 < throttle <= 1.0:
            problems.append(f"throttle {throttle:.3f} outside (0, 1]")
        if not -1.0 < elevator < 1.0:
            problems.append(f"elevator command {elevator:.3f} saturated")
        if abs(acc[0]) > 1e-3 or abs(acc[2]) > 1e-3 or abs(acc[4]) > 1e-4:
            problems.append(
                f"residuals udot {acc[0]:.2e} m/s², wdot {acc[2]:.2e} m/s², qdot {acc[4]:.2e} rad/s²"
            )
        if abs(rpm - c.engine_rpm) > 5.0:
            problems.append(f"engine at {rpm:.0f} rpm instead of {c.engine_rpm:.0f}")
        if problems:
            raise FlightError(
                f"trim failed at {c.altitude_m:g} m, {c.tas_mps:g} m/s: " + "; ".join(problems)
            )
        self.trim_result = result
        return result

    # -- flying -------------------------------------------------------------------------------
    def fly(
        self,
        gust: GustInput,
        start_time_s: float = 0.0,
        slow_every: int = 4,
        check_every_s: float = 0.5,
        max_altitude_change_m: float = 300.0,
        stall_alpha_rad: float = STALL_ALPHA_RAD,
    ) -> pd.DataFrame:
        """Fly from the trim through a gust history and record the true states every step.

        Parameters
        ----------
        gust : GustInput
            Gust per simulation step; its length sets the number of steps.
        start_time_s : float
            Time stamp of the first step [s] (negative to mark a settling period).
        slow_every : int
            Read the slowly varying states (:data:`SLOW_PROPERTIES`) every n-th step and
            interpolate linearly in between; 1 reads everything every step.
        check_every_s : float
            Interval of the divergence checks [s].
        max_altitude_change_m : float
            Altitude excursion from trim that counts as divergence [m].
        stall_alpha_rad : float
            Angle of attack that counts as a stall [rad].

        Returns
        -------
        pandas.DataFrame
            One row per step: ``t_s``, the states of :data:`RECORDED_PROPERTIES` in SI,
            ``alpha_true_rad`` and ``tas_mps`` (air-relative, from the body velocity and the gust
            exactly as JSBSim forms them), ``climb_rate_mps``, ``engine_rpm`` (read at every
            check, interpolated) and ``accel_up_true_mps2``.

        Raises
        ------
        FlightError
            NaN state, altitude change beyond the limit, stall, or an engine that stopped.
        """
        if self.trim_result is None:
            raise FlightError("fly() before trim()")
        if slow_every < 1:
            raise ValueError(f"slow_every: must be >= 1, got {slow_every}")
        w_up = np.asarray(gust.w_wing_up_mps, dtype=float)
        n_steps = w_up.size
        unknown = set(gust.hooks) - set(GUST_HOOK_PROPERTIES)
        if unknown:
            raise ValueError(
                f"gust.hooks: unknown {sorted(unknown)}; allowed {sorted(GUST_HOOK_PROPERTIES)}"
            )
        hook_setters = []
        for name, values in gust.hooks.items():
            values = np.asarray(values, dtype=float)
            if values.shape != w_up.shape:
                raise ValueError(f"gust.hooks[{name}]: {values.size} values for {n_steps} steps")
            hook_setters.append(
                (self.node(GUST_HOOK_PROPERTIES[name]).set_double_value, values.tolist())
            )
        gust_down_fps = (-w_up / FT_M).tolist()

        self.node("simulation/models/FGPropagate/enabled").set_double_value(1.0)
        set_gust = self.node("atmosphere/gust-down-fps").set_double_value
        fast = [self.node(prop).get_double_value for _, prop, _ in FAST_PROPERTIES]
        slow = [self.node(prop).get_double_value for _, prop, _ in SLOW_PROPERTIES]
        rpm_get = self.node(ENGINE_RPM_PROPERTY).get_double_value
        run = self.fdm.run
        # flat arrays of doubles: compact (8 bytes a value) and cheap to extend per step
        fast_rows = array("d")
        slow_rows = array("d")
        slow_at: list[int] = []
        rpm_at: list[int] = []
        rpm_values: list[float] = []
        record_fast, record_slow = fast_rows.extend, slow_rows.extend
        n_fast, n_slow = len(fast), len(slow)
        check_steps = max(slow_every, int(round(check_every_s / self.dt_s)))
        checked_fast, checked_slow = 0, 0
        # the five fast reads unpacked: a tuple of direct calls is the cheapest per-step record
        get_u, get_w, get_q, get_theta, get_fbz = fast
        for first in range(0, n_steps, slow_every):
            last = min(first + slow_every, n_steps)
            for i in range(first, last):
                set_gust(gust_down_fps[i])
                if hook_setters:
                    for setter, values in hook_setters:
                        setter(values[i])
                run()
                record_fast((get_u(), get_w(), get_q(), get_theta(), get_fbz()))
            record_slow([get() for get in slow])
            slow_at.append(last - 1)
            if last - checked_fast >= check_steps or last == n_steps:
                rpm_at.append(last - 1)
                rpm_values.append(rpm_get())
                self._check(
                    fast_rows[checked_fast * n_fast :],
                    slow_rows[checked_slow * n_slow :],
                    rpm_values[-1],
                    stall_alpha_rad,
                    max_altitude_change_m,
                    w_up[checked_fast:last],
                    start_time_s + (last - 1) * self.dt_s,
                )
                checked_fast, checked_slow = last, len(slow_rows) // n_slow
        steps = np.arange(n_steps)
        fast_raw = np.frombuffer(fast_rows, dtype=float).reshape(n_steps, n_fast)
        slow_raw = np.frombuffer(slow_rows, dtype=float).reshape(-1, n_slow)
        columns = {
            name: fast_raw[:, j] * factor for j, (name, _, factor) in enumerate(FAST_PROPERTIES)
        }
        for j, (name, _, factor) in enumerate(SLOW_PROPERTIES):
            columns[name] = np.interp(steps, slow_at, slow_raw[:, j] * factor)
        alpha_rad, tas_mps = air_relative(columns, w_up)
        columns["alpha_true_rad"] = alpha_rad
        columns["tas_mps"] = tas_mps
        columns["climb_rate_mps"] = climb_rate(columns)
        columns["engine_rpm"] = np.interp(steps, rpm_at, rpm_values)
        mass_kg = self.fdm["inertia/mass-slugs"] * SLUG_KG
        g_mps2 = self.fdm["accelerations/gravity-ft_sec2"] * FT_M
        # kinematic acceleration along body z: specific force plus gravity's body-z part
        accel_down = columns.pop("fbz_n") / mass_kg + g_mps2 * np.cos(
            columns["theta_true_rad"]
        ) * np.cos(columns["phi_rad"])
        columns["accel_up_true_mps2"] = -(accel_down - self._trim_accel_down_mps2)
        ordered = {name: columns[name] for name in TRUTH_COLUMNS if name in columns}
        import pandas as pd

        return pd.DataFrame({"t_s": start_time_s + steps * self.dt_s, **ordered})

    def _check(
        self,
        fast_rows,
        slow_rows,
        engine_rpm: float,
        stall_alpha_rad: float,
        max_altitude_change_m: float,
        w_up_mps: np.ndarray,
        t_s: float,
    ) -> None:
        fast_block = np.asarray(fast_rows, dtype=float).reshape(-1, len(FAST_PROPERTIES))
        slow_block = np.asarray(slow_rows, dtype=float).reshape(-1, len(SLOW_PROPERTIES))
        if not (np.all(np.isfinite(fast_block)) and np.all(np.isfinite(slow_block))):
            raise FlightError(f"state became NaN/inf by t = {t_s:.2f} s")
        slow_names = [name for name, _, _ in SLOW_PROPERTIES]
        altitude = slow_block[:, slow_names.index("altitude_m")] * FT_M
        dh = np.max(np.abs(altitude - self.condition.altitude_m), initial=0.0)
        if dh > max_altitude_change_m:
            raise FlightError(
                f"diverged: altitude changed by {dh:.0f} m (> {max_altitude_change_m:g} m) "
                f"by t = {t_s:.2f} s"
            )
        states = {name: fast_block[:, j] * f for j, (name, _, f) in enumerate(FAST_PROPERTIES)}
        # lateral states at their last reading: the stall check needs only a close α
        for j, (name, _, factor) in enumerate(SLOW_PROPERTIES):
            states[name] = np.full(
                len(fast_block), slow_block[-1, j] * factor if len(slow_block) else 0.0
            )
        alpha, _ = air_relative(states, w_up_mps[: len(fast_block)])
        if np.max(np.abs(alpha), initial=0.0) > stall_alpha_rad:
            raise FlightError(
                f"stall: angle of attack {np.degrees(np.max(np.abs(alpha))):.1f} deg "
                f"(limit {np.degrees(stall_alpha_rad):.1f}) by t = {t_s:.2f} s"
            )
        if not engine_rpm >= 0.5 * self.trim_result.engine_rpm:
            raise FlightError(f"engine stopped: {engine_rpm:.0f} rpm at t = {t_s:.2f} s")

    # -- linearisation ------------------------------------------------------------------------
    def linearise_longitudinal(
        self, step_fraction: float = 1e-3, frames: int = 6
    ) -> LongitudinalModel:
        """Longitudinal state matrix of the JSBSim model by central differences at the trim.

        The rigid body is frozen; each perturbed state (u, w, q, θ) is set, a few frames are run
        so that JSBSim's α̇ (computed from the previous frame's accelerations) converges to the
        value consistent with the perturbed ẇ, and (u̇, ẇ, q̇) are read. The gust column is
        obtained the same way from ``atmosphere/gust-down-fps``.

        Parameters
        ----------
        step_fraction : float
            Perturbation size relative to the trim airspeed (for u, w [m/s]) and in rad for q, θ.
        frames : int
            Frozen frames run per evaluation (α̇ fixed-point iterations).

        Returns
        -------
        LongitudinalModel
            State matrix over x = (u [m/s], w [m/s], q [rad/s], θ [rad]) and gust input column.
        """
        if self.trim_result is None:
            raise FlightError("linearise before trim()")
        fdm = self.fdm
        propagate = self.node("simulation/models/FGPropagate/enabled")
        propagate.set_double_value(0.0)
        trim_u = fdm["velocities/u-fps"] * FT_M
        trim_w = fdm["velocities/w-fps"] * FT_M
        trim_theta = fdm["attitude/theta-rad"]
        x0 = np.array([trim_u, trim_w, 0.0, trim_theta])

        def derivatives(
            x: np.ndarray,
            gust_up_mps: float = 0.0,
            hook: str | None = None,
            hook_value: float = 0.0,
        ) -> np.ndarray:
            fdm["ic/h-sl-ft"] = self.condition.altitude_m / FT_M
            fdm["ic/u-fps"] = x[0] / FT_M
            fdm["ic/v-fps"] = 0.0
            fdm["ic/w-fps"] = x[1] / FT_M
            fdm["ic/theta-rad"] = x[3]
            fdm["ic/phi-rad"] = 0.0
            fdm["ic/psi-true-rad"] = 0.0
            fdm["ic/q-rad_sec"] = x[2]
            fdm["ic/p-rad_sec"] = 0.0
            fdm["ic/r-rad_sec"] = 0.0
            fdm["atmosphere/gust-down-fps"] = -gust_up_mps / FT_M
            for name, prop in GUST_HOOK_PROPERTIES.items():
                fdm[prop] = hook_value if name == hook else 0.0
            fdm.run_ic()
            for _ in range(frames):
                fdm.run()
            acc = self.body_accelerations()
            return np.array([acc[0], acc[2], acc[4], x[2]])

        steps = np.array(
            [step_fraction * trim_u, step_fraction * trim_u, step_fraction, step_fraction]
        )
        state_matrix = np.empty((4, 4))
        for j in range(4):
            dx = np.zeros(4)
            dx[j] = steps[j]
            state_matrix[:, j] = (derivatives(x0 + dx) - derivatives(x0 - dx)) / (2 * steps[j])
        gust_step = step_fraction * trim_u
        gust_column = (derivatives(x0, gust_step) - derivatives(x0, -gust_step)) / (2 * gust_step)
        hook_columns = {
            name: (
                derivatives(x0, hook=name, hook_value=step_fraction)
                - derivatives(x0, hook=name, hook_value=-step_fraction)
            )
            / (2 * step_fraction)
            for name in GUST_HOOK_PROPERTIES
            if self._pm.hasNode(GUST_HOOK_PROPERTIES[name])
        }
        centre = derivatives(x0)
        fdm["atmosphere/gust-down-fps"] = 0.0
        # restore the trimmed state for any later flight
        self._set_state(self.trim_result.alpha_rad)
        self._set_controls(self.trim_result.throttle, self.trim_result.elevator_norm)
        return LongitudinalModel(
            state_matrix=state_matrix,
            gust_column=gust_column,
            hook_columns=hook_columns,
            trim_derivatives=centre,
            tas_mps=self.condition.tas_mps,
            trim_u_mps=float(trim_u),
        )


@dataclass(frozen=True)
class Mode:
    """One oscillatory or real mode of a linear model."""

    name: str
    eigenvalue_real_radps: float
    eigenvalue_imag_radps: float
    frequency_hz: float
    damping_ratio: float
    period_s: float


@dataclass(frozen=True)
class LongitudinalModel:
    """Linear longitudinal model x' = A x + b w_gust (+ Σ b_h h), x = (u, w, q, θ) in SI units.

    ``gust_column`` b is per m/s of updraft at the CG; ``hook_columns`` b_h per unit of each gust
    hook of :data:`GUST_HOOK_PROPERTIES` (rad, rad/s or coefficient).
    """

    state_matrix: np.ndarray
    gust_column: np.ndarray
    trim_derivatives: np.ndarray
    tas_mps: float
    hook_columns: dict = field(default_factory=dict)
    trim_u_mps: float | None = None

    def accel_up_row(self) -> tuple[np.ndarray, float]:
        """Output row (c, d) with accel_up = c·x + d·w_gust [m/s²]: accel_up = u₀ q − ẇ.

        u₀ is the trim body-axis velocity V cos α (the ω × V term of the body-z acceleration).
        """
        c = -self.state_matrix[1].copy()
        c[2] += self.trim_u_mps if self.trim_u_mps is not None else self.tas_mps
        return c, float(-self.gust_column[1])

    def modes(self) -> dict[str, Mode]:
        """Short period (the faster complex pair) and phugoid (the slower one)."""
        eigenvalues = np.linalg.eigvals(self.state_matrix)
        complex_pairs = sorted((ev for ev in eigenvalues if ev.imag > 0), key=lambda ev: abs(ev))
        if len(complex_pairs) < 2:
            raise FlightError(
                f"expected two oscillatory longitudinal modes, eigenvalues {eigenvalues}"
            )
        out = {}
        for name, ev in (("phugoid", complex_pairs[0]), ("short_period", complex_pairs[-1])):
            wn = abs(ev)
            out[name] = Mode(
                name,
                float(ev.real),
                float(ev.imag),
                float(wn / (2 * np.pi)),
                float(-ev.real / wn),
                float(2 * np.pi / ev.imag),
            )
        return out


# ==============================================================================================
# Engine test cell (TR-238 engine experiments, pipeline/experiments/engine.py)
# ==============================================================================================
#
# The engines of a JSBSim model at a flight condition, either with the airframe frozen
# (``simulation/models/FGPropagate/enabled = 0``: an engine test cell at altitude and speed; the
# engines, propellers and FCS keep running) or in free trimmed flight with the controls fixed.
#
# JSBSim 1.3.3 facts used here (measured):
# - FGPropeller integrates the rotor by explicit Euler, I dω_p/dt = (P_engine − P_required)/ω_p
#   with I the propeller file's ixx and ω_p the propeller speed (no gear-ratio factor in 1.3.3);
#   at the crankshaft (ω_e = G ω_p) that is (I/G²) dω_e/dt = (P_engine − P_required)/ω_e.
# - ``propulsion/engine[n]/constant-speed-mode = 0`` switches the governor off and holds the
#   blade angle; ``blade-angle`` is then writable. With it = 1 the governor moves the pitch each
#   frame by −(rpm_req − rpm)/10 deg, rpm_req = minrpm + (maxrpm − minrpm)·advance (propeller rpm).
# - FGPiston lags the manifold pressure by Euler steps TMAP −= (TMAP − target)·dt/man-press-lag
#   (pole 1 − dt/T_m per frame); the target depends on throttle and rpm. The throttle reaches
#   the engine in the frame it is written (no FCS throttle channel in the project's model).
# - FGTurbine slews N1/N2 towards the throttle's target at fixed rates (no torque balance).

LB_KG = 0.45359237
SLUGFT2_KGM2 = SLUG_KG * FT_M**2

#: Recorded engine outputs: (column, property under propulsion/engine[0]/, factor, offset) to SI
#: (temperatures to kelvin). The speed output comes first.
PISTON_OUTPUTS = (
    ("engine_rpm", "engine-rpm", 1.0, 0.0),
    ("thrust_n", "thrust-lbs", LBF_N, 0.0),
    ("map_pa", "map-pa", 1.0, 0.0),
    ("fuel_flow_kgps", "fuel-flow-rate-pps", LB_KG, 0.0),
    ("egt_k", "egt-degF", 5.0 / 9.0, 273.15 - 32.0 * 5.0 / 9.0),
)
TURBINE_OUTPUTS = (
    ("n2_pct", "n2", 1.0, 0.0),
    ("n1_pct", "n1", 1.0, 0.0),
    ("thrust_n", "thrust-lbs", LBF_N, 0.0),
    ("fuel_flow_kgps", "fuel-flow-rate-pps", LB_KG, 0.0),
)


def shipped_aircraft() -> tuple[str, ...]:
    """Names of the aircraft models shipped in JSBSim's own data folder."""
    folder = jsbsim_root() / "aircraft"
    if not folder.is_dir():
        return ()
    return tuple(sorted(p.name for p in folder.iterdir() if (p / f"{p.name}.xml").is_file()))


def project_aircraft(aircraft_root: Path | None = None) -> tuple[str, ...]:
    """Names of the models in a folder of JSBSim model folders (``NAME/NAME.xml``).

    Parameters
    ----------
    aircraft_root : pathlib.Path, optional
        Folder holding the aircraft folders; default the project's
        (:func:`pipeline.data.aircraft_root`).
    """
    root = Path(aircraft_root) if aircraft_root is not None else package_data.aircraft_root()
    if not root.is_dir():
        return ()
    return tuple(sorted(p.name for p in root.iterdir() if (p / f"{p.name}.xml").is_file()))


def engine_file_folders(model_folder: Path) -> tuple[Path, ...]:
    """The folders JSBSim searches for the engine and thruster files a model names.

    The model's own ``Engines/`` and ``engine/`` folders, then JSBSim's data folder ``engine/``
    (what :meth:`jsbsim.FGFDMExec.load_model` finds with the aircraft path set to the model's
    parent and the default engine path).

    Parameters
    ----------
    model_folder : pathlib.Path
        The model's folder (``.../queenair_b65``).
    """
    model_folder = Path(model_folder)
    default_engines = jsbsim_root() / "engine"
    return (model_folder / "Engines", model_folder / "engine", default_engines)


def _find_definition(model_folder: Path, what: str, name: str) -> Path:
    folders = engine_file_folders(model_folder)
    for folder in folders:
        if (folder / f"{name}.xml").is_file():
            return folder / f"{name}.xml"
    where = ", ".join(str(f) for f in folders[:-1]) + f" or {folders[-1]}"
    raise AircraftNotFoundError(
        f"aircraft: {what} file '{name}.xml' of model '{model_folder.name}' not found "
        f"(looked in {where})"
    )


def _model_tree(model_folder: Path):
    model_file = Path(model_folder) / f"{Path(model_folder).name}.xml"
    if not model_file.is_file():
        raise AircraftNotFoundError(
            f"aircraft: no model '{Path(model_folder).name}' (looked for {model_file})"
        )
    try:
        return ET.parse(model_file).getroot()
    except ET.ParseError as exc:
        raise AircraftNotFoundError(f"aircraft: {model_file}: not valid XML ({exc})") from None


def _engine_elements(root):
    for engine in root.findall("propulsion/engine"):
        thruster = engine.find("thruster")
        yield engine.get("file"), thruster.get("file") if thruster is not None else None


def check_model_files(model_folder: Path) -> None:
    """Check that a JSBSim model's file and every engine and thruster file it names exist.

    Parameters
    ----------
    model_folder : pathlib.Path
        The model's folder (``NAME/`` holding ``NAME.xml``).

    Raises
    ------
    AircraftNotFoundError
        One line naming the first missing file and where it was looked for.
    """
    root = _model_tree(model_folder)
    for engine, thruster in _engine_elements(root):
        if engine:
            _find_definition(Path(model_folder), "engine", engine)
        if thruster:
            _find_definition(Path(model_folder), "thruster (propeller)", thruster)


def _engine_definition_files(model_folder: Path):
    """XML roots of the first engine and its thruster (located as JSBSim locates them)."""
    model_folder = Path(model_folder)
    first = next(_engine_elements(_model_tree(model_folder)), None)
    if first is None:
        raise FlightError(f"aircraft '{model_folder.name}' has no engine")
    engine, thruster = first
    return tuple(
        ET.parse(_find_definition(model_folder, what, name)).getroot() if name else None
        for what, name in (("engine", engine), ("thruster (propeller)", thruster))
    )


def _xml_number(root, tag: str, default: float) -> float:
    element = root.find(tag) if root is not None else None
    return float(element.text) if element is not None and element.text else default


class EngineTestCell:
    """The engines of a JSBSim model at a flight condition, for transfer-function experiments.

    Implements the plant interface of :mod:`pipeline.experiments.engine`: set an operating point, return to
    it, run a throttle history step by step while recording the engine outputs, and give steady
    points (speed held by the propeller governor, or free-running at fixed pitch) for the
    static prediction. The throttle signal goes to every engine; outputs are engine 0's.

    Parameters
    ----------
    aircraft : str
        A model of ``aircraft_root`` or one shipped with JSBSim (e.g. ``T38``).
    altitude_m : float
        Altitude above sea level [m].
    tas_mps : float
        True airspeed [m/s].
    sim_rate_hz : float
        JSBSim step rate [Hz] (≥ 100).
    mode : {"test_cell", "free_flight"}
        Airframe frozen at the condition, or free trimmed flight with the controls fixed
        (piston-propeller project models only).
    aircraft_root : pathlib.Path, optional
        Folder of model folders searched before JSBSim's own; default the project's
        (:func:`pipeline.data.aircraft_root`).
    """

    #: Longest settling run of a steady point before giving up [s].
    MAX_SETTLE_S = 120.0
    #: A steady point is settled when the speed changes by less than this per second [-].
    SETTLE_TOLERANCE = 1e-9

    def __init__(
        self,
        aircraft: str,
        altitude_m: float,
        tas_mps: float,
        sim_rate_hz: float = 200.0,
        mode: str = "test_cell",
        aircraft_root: Path | None = None,
    ) -> None:
        if mode not in ("test_cell", "free_flight"):
            raise ValueError(f"mode must be 'test_cell' or 'free_flight', got {mode!r}")
        if sim_rate_hz < 100:
            raise ValueError(f"sim_rate_hz: must be >= 100, got {sim_rate_hz}")
        self.aircraft = aircraft
        self.altitude_m = float(altitude_m)
        self.tas_mps = float(tas_mps)
        self.mode = mode
        self.dt_s = 1.0 / sim_rate_hz
        self.aircraft_root = (
            Path(aircraft_root) if aircraft_root is not None else package_data.aircraft_root()
        )
        default_root = jsbsim_root()
        if aircraft in project_aircraft(self.aircraft_root):
            self.source = "project"
            folder = self.aircraft_root / aircraft
        elif aircraft in shipped_aircraft():
            self.source = "jsbsim"
            folder = default_root / "aircraft" / aircraft
        else:
            raise AircraftNotFoundError(
                f"aircraft: no model '{aircraft}' under {self.aircraft_root} or in JSBSim's data"
            )
        check_model_files(folder)
        engine_xml, thruster_xml = _engine_definition_files(folder)
        fdm = self._new_exec()
        pm = fdm.get_property_manager()
        if pm.hasNode("propulsion/engine[0]/map-pa"):
            self.engine_type = "piston"
        elif pm.hasNode("propulsion/engine[0]/n2"):
            self.engine_type = "turbine"
        else:
            raise FlightError(f"aircraft '{aircraft}': engine type not supported (piston, turbine)")
        self._n_engines = fdm.get_propulsion().get_num_engines()
        if self.engine_type == "piston":
            if thruster_xml is None or thruster_xml.tag != "propeller":
                raise FlightError(f"aircraft '{aircraft}': piston engine without a propeller")
            if self.source != "project":
                raise FlightError(
                    f"aircraft '{aircraft}': piston operating points need the project's trim "
                    "(Airplane); use a project model or a turbine"
                )
            self._output_table = PISTON_OUTPUTS
            gear = _xml_number(thruster_xml, "gearratio", 1.0)
            self._gear_ratio = gear
            self._governor_rpm = (
                _xml_number(thruster_xml, "minrpm", 0.0),
                _xml_number(thruster_xml, "maxrpm", 0.0),
            )
            #: Rotor inertia at the crankshaft in JSBSim's rotor equation, I/G² [kg m²].
            self.rotor_inertia_kgm2 = _xml_number(thruster_xml, "ixx", 0.0) * SLUGFT2_KGM2 / gear**2
            lag_s = _xml_number(engine_xml, "man-press-lag", 1.0)  # FGPiston's default
            #: The manifold lag JSBSim's Euler step realises at this step size [s].
            self.intake_lag_s = (
                -self.dt_s / math.log(1.0 - self.dt_s / lag_s) if lag_s > self.dt_s else self.dt_s
            )
            self.intake_output = "map_pa"
            self.load_outputs = ("thrust_n",)
            self.speed_to_radps = 2.0 * math.pi / 60.0
        else:
            if mode == "free_flight":
                raise FlightError("free_flight needs a piston-propeller project model to trim")
            self._output_table = TURBINE_OUTPUTS
            self.rotor_inertia_kgm2 = None
            self.intake_lag_s = None
            self.intake_output = None
            self.load_outputs = ()
            self.speed_to_radps = None
        if mode == "free_flight" and self.source != "project":
            raise FlightError("free_flight needs a project model (the trim is the project's)")
        self.outputs = tuple(name for name, *_ in self._output_table)
        self.speed_output = self.outputs[0]
        #: Outputs recorded as the mean of the frames either side of the sample instant (see
        #: :meth:`run`): the piston engine's rotor speed.
        self.half_frame_outputs = (self.speed_output,) if self.engine_type == "piston" else ()
        self._half_frame_columns = [self.outputs.index(n) for n in self.half_frame_outputs]
        #: What the recording does to the raw JSBSim outputs, for the run's summary.
        self.recording_note = (
            f"{self.speed_output} recorded half a frame back (mean of the frames either side "
            "of each sample instant): JSBSim's rotor step uses the manifold pressure of the "
            "frame's end and leads the exact response by half a frame"
            if self.half_frame_outputs
            else None
        )
        self._fdm = fdm if self.engine_type == "turbine" else None
        if self.engine_type == "turbine":
            self._start_turbine(fdm)
        self._airplane: Airplane | None = None
        self._op: dict | None = None
        self._governed = False

    # -- set-up -------------------------------------------------------------------------------
    def _new_exec(self) -> jsbsim.FGFDMExec:
        if self.source == "project":
            return _set_up_exec(self.aircraft, self.dt_s, self.aircraft_root)
        import jsbsim

        jsbsim.FGJSBBase().debug_lvl = 0
        fdm = jsbsim.FGFDMExec(str(jsbsim_root()))
        fdm.set_debug_level(0)
        fdm.set_dt(self.dt_s)
        if not fdm.load_model(self.aircraft):
            raise FlightError(f"JSBSim could not load aircraft '{self.aircraft}'")
        return fdm

    def _start_turbine(self, fdm) -> None:
        fdm["ic/h-sl-ft"] = self.altitude_m / FT_M
        fdm["ic/vt-fps"] = self.tas_mps / FT_M
        fdm["ic/gamma-rad"] = 0.0
        fdm["ic/alpha-rad"] = 0.03
        fdm["propulsion/set-running"] = -1  # before run_ic: afterwards it is ignored
        fdm.run_ic()
        fdm["simulation/models/FGPropagate/enabled"] = 0
        # no fuel freeze: FGTurbine skips its fuel-flow computation when fuel is frozen, and
        # the frozen airframe does not feel the mass change

    def _node(self, name: str):
        pm = self._fdm.get_property_manager()
        if not pm.hasNode(name):
            raise KeyError(f"JSBSim property '{name}' does not exist in model '{self.aircraft}'")
        return pm.get_node(name, False)

    def _set_throttle(self, value: float) -> None:
        for i in range(self._n_engines):
            self._fdm[f"fcs/throttle-cmd-norm[{i}]"] = value

    def _read(self) -> dict[str, float]:
        fdm = self._fdm
        return {
            name: fdm[f"propulsion/engine[0]/{prop}"] * factor + offset
            for name, prop, factor, offset in self._output_table
        }

    def _governor(self, on: bool, speed_rpm: float | None = None) -> None:
        fdm = self._fdm
        for i in range(self._n_engines):
            fdm[f"propulsion/engine[{i}]/constant-speed-mode"] = 1.0 if on else 0.0
            if on:
                low, high = self._governor_rpm
                fdm[f"fcs/advance-cmd-norm[{i}]"] = (speed_rpm / self._gear_ratio - low) / (
                    high - low
                )
            else:
                fdm[f"propulsion/engine[{i}]/blade-angle"] = self._op["blade_angle_deg"]

    def _settle(self, watch_blade: bool = False) -> None:
        """Run frames until the speed (and blade angle) stop changing."""
        fdm = self._fdm
        speed_prop = f"propulsion/engine[0]/{self._output_table[0][1]}"
        chunk = max(1, int(round(0.5 / self.dt_s)))
        previous = (
            fdm[speed_prop],
            fdm["propulsion/engine[0]/blade-angle"] if watch_blade else 0.0,
        )
        for _ in range(int(self.MAX_SETTLE_S / (chunk * self.dt_s))):
            for _ in range(chunk):
                fdm.run()
            now = (fdm[speed_prop], fdm["propulsion/engine[0]/blade-angle"] if watch_blade else 0.0)
            speed_change = abs(now[0] - previous[0]) / max(abs(now[0]), 1.0)
            blade_change = abs(now[1] - previous[1])
            if not math.isfinite(now[0]):
                raise FlightError("engine state became NaN while settling")
            if speed_change < self.SETTLE_TOLERANCE * chunk * self.dt_s and blade_change < 1e-9:
                return
            previous = now
        raise FlightError(f"engine did not settle within {self.MAX_SETTLE_S:g} s")

    # -- plant interface ----------------------------------------------------------------------
    def operating_point(self, speed: float) -> dict:
        """Set up the operating point at ``speed`` and settle there.

        Piston: the airplane is trimmed straight and level at the condition with the governor
        holding ``speed`` [rpm]; then the governor is switched off and the blade angle held
        (fixed pitch). Turbine: the throttle giving steady N2 = ``speed`` [%] is found.

        Parameters
        ----------
        speed : float
            Operating speed: engine rpm (piston) or N2 [%] (turbine).

        Returns
        -------
        dict
            ``speed``, ``throttle`` and the steady outputs (piston also ``blade_angle_deg``).
        """
        if self.engine_type == "piston":
            condition = FlightCondition(self.altitude_m, self.tas_mps, float(speed))
            airplane = Airplane(self.aircraft, condition, 1.0 / self.dt_s, self.aircraft_root)
            trim = airplane.trim()
            self._airplane = airplane
            self._fdm = airplane.fdm
            self._op = {
                "speed": float(speed),
                "throttle": float(trim.throttle),
                "blade_angle_deg": float(trim.blade_angle_deg),
                "alpha_rad": float(trim.alpha_rad),
                "elevator_norm": float(trim.elevator_norm),
            }
            self._governor(False)
            self._fdm["simulation/models/FGPropagate/enabled"] = 0
            self._set_throttle(self._op["throttle"])
            self._settle()
        else:
            from scipy.optimize import brentq

            def miss(throttle: float) -> float:
                self._set_throttle(throttle)
                self._settle()
                return self._read()[self.speed_output] - speed

            if not miss(0.0) < 0 < miss(1.0):
                raise FlightError(f"N2 = {speed:g} % is outside the engine's idle-to-maximum range")
            throttle = brentq(miss, 0.0, 1.0, xtol=1e-10)
            self._op = {"speed": float(speed), "throttle": float(throttle)}
            self._set_throttle(throttle)
            self._settle()
        return {**self._op, **self._read()}

    def restore(self) -> None:
        """Return to the operating point's steady state (free flight: trim again)."""
        if self._op is None:
            raise FlightError("restore() before operating_point()")
        if self.mode == "free_flight":
            op = dict(self._op)
            self.operating_point(op["speed"])
            self._fdm["simulation/models/FGPropagate/enabled"] = 1
            return
        if self.engine_type == "piston":
            if self._governed:
                self._governor(False)  # back to the operating point's blade angle first
                self._governor(True, self._op["speed"])
            else:
                self._governor(False)
        self._set_throttle(self._op["throttle"])
        self._settle(watch_blade=self._governed)

    def set_governed(self, on: bool) -> None:
        """Propeller governor on (holding the operating speed) or off (fixed pitch) from the next
        :meth:`restore` on; with it on, :meth:`run` also records ``blade_angle_deg``.

        Parameters
        ----------
        on : bool
            True: governor holds the speed; False: blade angle fixed.
        """
        if self.engine_type != "piston":
            raise FlightError("set_governed() needs a constant-speed propeller")
        if self.mode == "free_flight" and on:
            raise FlightError("the governed loop is identified in the test cell")
        self._governed = bool(on)

    def run(self, throttle, record_every: int) -> dict[str, np.ndarray]:
        """Apply a throttle history, one value per step, recording every ``record_every`` steps.

        Sample j is read at t_j = j·record_every·dt, before the command ``throttle[j·record_every]``
        is applied, so that a command changing at sample instants is a zero-order hold on the
        record's grid (the recorded input is ``throttle[::record_every]``).

        The piston engine's rotor speed is recorded half a frame back: FGPiston updates the
        manifold pressure with the frame's throttle before FGPropeller integrates the rotor with
        the power of that updated pressure (a semi-implicit Euler step), so the rotor speed after
        a frame is the exact response's value half a frame later. The recorded speed at t_j is
        the mean of the rotor speeds after the frames ending at t_j − dt and t_j (linear
        interpolation to the frame instant; :attr:`half_frame_outputs`). Without it, every fit
        of the speed finds an advance of dt/2 on the recorded command.

        Parameters
        ----------
        throttle : array_like
            Throttle command per simulation step [-].
        record_every : int
            Simulation steps per recorded sample [-].

        Returns
        -------
        dict[str, numpy.ndarray]
            ``t_s`` and every output (free flight also ``tas_mps``; governed also
            ``blade_angle_deg``), one value per sample.
        """
        throttle = np.asarray(throttle, dtype=float)
        record_every = int(record_every)
        if record_every < 1 or throttle.size % record_every:
            raise ValueError("throttle: length must be a multiple of record_every >= 1")
        if self._op is None:
            raise FlightError("run() before operating_point()")
        fdm = self._fdm
        if self.mode == "free_flight":
            fdm["simulation/models/FGPropagate/enabled"] = 1
        setters = [
            self._node(f"fcs/throttle-cmd-norm[{i}]").set_double_value
            for i in range(self._n_engines)
        ]
        getters = [
            self._node(f"propulsion/engine[0]/{prop}").get_double_value
            for _, prop, _, _ in self._output_table
        ]
        if self.mode == "free_flight":
            getters.append(self._node("velocities/vt-fps").get_double_value)
        if self._governed:
            getters.append(self._node("propulsion/engine[0]/blade-angle").get_double_value)
        run = fdm.run
        values = throttle.tolist()
        rows = []
        n_samples = throttle.size // record_every
        half = [getters[j] for j in self._half_frame_columns]
        # the rotor speed one frame before each sample instant (steady before the first)
        before = [get() for get in half]
        previous_rows = []
        for j in range(n_samples):
            rows.append([get() for get in getters])
            previous_rows.append(before)
            chunk = values[j * record_every : (j + 1) * record_every]
            for k, value in enumerate(chunk):
                if k == len(chunk) - 1:
                    before = [get() for get in half]
                for set_throttle in setters:
                    set_throttle(value)
                run()
        data = np.array(rows, dtype=float).reshape(n_samples, len(getters))
        if half:
            previous = np.array(previous_rows, dtype=float).reshape(n_samples, len(half))
            data[:, self._half_frame_columns] = 0.5 * (data[:, self._half_frame_columns] + previous)
        if not np.all(np.isfinite(data)):
            raise FlightError("engine state became NaN during the test")
        out = {"t_s": np.arange(n_samples) * record_every * self.dt_s}
        for j, (name, _, factor, offset) in enumerate(self._output_table):
            out[name] = data[:, j] * factor + offset
        if self.mode == "free_flight":
            out["tas_mps"] = data[:, len(self._output_table)] * FT_M
        if self._governed:
            out["blade_angle_deg"] = data[:, -1]
        speed = out[self.speed_output]
        if np.min(speed) < 0.5 * self._op["speed"]:
            raise FlightError(f"engine stopped: speed fell to {np.min(speed):.0f}")
        return out

    def steady_point(self, throttle: float, speed: float | None = None) -> dict[str, float]:
        """A settled engine state with the airframe frozen.

        Parameters
        ----------
        throttle : float
            Throttle command [-].
        speed : float, optional
            Speed held by the propeller governor [rpm] (piston only); None: free-running at the
            operating point's fixed blade angle.

        Returns
        -------
        dict[str, float]
            Every output and ``shaft_power_w`` (engine shaft power, piston) [SI].
        """
        if self._op is None:
            raise FlightError("steady_point() before operating_point()")
        self._fdm["simulation/models/FGPropagate/enabled"] = 0
        if speed is not None:
            if self.engine_type != "piston":
                raise FlightError("steady_point(speed=...) needs a propeller governor")
            low, high = self._governor_rpm
            if not low <= speed / self._gear_ratio <= high:
                raise FlightError(f"speed {speed:g} rpm outside the governor range")
            self._governor(True, speed)
        elif self.engine_type == "piston":
            self._governor(False)
        self._set_throttle(float(throttle))
        self._settle(watch_blade=speed is not None)
        out = self._read()
        if self.engine_type == "piston":
            out["shaft_power_w"] = self._fdm["propulsion/engine[0]/power-hp"] * HP_W
            out["blade_angle_deg"] = self._fdm["propulsion/engine[0]/blade-angle"]
        return out
