"""The airplane data the airframe elements need, and the element switches.

:data:`QUEEN_AIR` mirrors the JSBSim model ``aircraft/queenair_b65`` (its header documents the
stations and the gust-hook coefficients; ``tests/test_airframe.py`` checks the two agree).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from pipeline.airframe import _checks
from pipeline.airframe.bending import (
    STRUCTURAL_DAMPING_RATIO,
    BendingDamping,
    BendingMode,
    derive_bending_damping,
)
from pipeline.airframe.planform import WingPlanform

#: Gust hooks of the JSBSim model, by the names :class:`pipeline.flight.GustInput` accepts.
HOOK_NAMES = (
    "wing_alpha_correction_rad",
    "tail_alpha_correction_rad",
    "alphadot_rad_s",
    "roll_moment_coefficient",
)


@dataclass(frozen=True)
class AirframeData:
    """Geometry, stations and aerodynamic data of the airplane for the airframe elements.

    Parameters
    ----------
    planform : WingPlanform
        The wing [-].
    chord_m : float
        Mean aerodynamic chord c used for the unsteady lift (semichord b = c/2) [m].
    vane_m : float
        Vane tip ahead of the CG [m].
    wing_ac_m : float
        Wing aerodynamic centre (quarter chord) relative to the CG, negative behind [m].
    tail_m : float
        Horizontal-tail aerodynamic centre relative to the CG, negative behind [m].
    wing_lift_slope_per_rad : float
        Wing(-body) share of C_Lα, the JSBSim coefficient of ``gust/wing-alpha-correction-rad``
        [1/rad].
    tail_lift_slope_per_rad : float
        Tail share of C_Lα including the downwash factor, a_t η (S_t/S)(1 − dε/dα), the JSBSim
        coefficient of ``gust/tail-alpha-correction-rad`` [1/rad].
    downwash_gradient : float
        dε/dα at the tail [-].
    roll_damping_per_rad : float
        C_lp of the model, which calibrates the gust rolling moment [1/rad].
    """

    planform: WingPlanform = field(default_factory=WingPlanform)
    chord_m: float = 1.90
    vane_m: float = 4.46
    wing_ac_m: float = -0.17
    tail_m: float = -5.5
    wing_lift_slope_per_rad: float = 4.76
    tail_lift_slope_per_rad: float = 0.72
    downwash_gradient: float = 0.45
    roll_damping_per_rad: float = -0.50

    def __post_init__(self):
        if not isinstance(self.planform, WingPlanform):
            raise ValueError("planform must be a WingPlanform")
        _checks.positive("chord_m", self.chord_m)
        for name in ("vane_m", "wing_ac_m", "tail_m", "roll_damping_per_rad"):
            _checks.finite(name, getattr(self, name))
        if not self.tail_m < self.wing_ac_m < self.vane_m:
            raise ValueError("stations must satisfy tail_m < wing_ac_m < vane_m")
        _checks.positive("wing_lift_slope_per_rad", self.wing_lift_slope_per_rad)
        _checks.positive("tail_lift_slope_per_rad", self.tail_lift_slope_per_rad)
        _checks.fraction("downwash_gradient", self.downwash_gradient)

    @property
    def wing_le_m(self) -> float:
        """Leading edge of the mean chord relative to the CG (AC + c/4) [m]."""
        return self.wing_ac_m + 0.25 * self.chord_m

    @property
    def tail_lift_slope_isolated_per_rad(self) -> float:
        """Tail lift per rad of the tail's own angle, a_t η S_t/S = slope / (1 − dε/dα) [1/rad]."""
        return self.tail_lift_slope_per_rad / (1.0 - self.downwash_gradient)


#: The Queen Air of ``aircraft/queenair_b65`` (stations, hook coefficients, Beech 99 C_lp).
QUEEN_AIR = AirframeData()


@dataclass(frozen=True)
class AirframeElements:
    """Which airframe-fidelity elements are on (the scenario's ``airframe:`` section).

    Spanwise gust structure is not a switch here: it is on when the gust is given in strips.

    Parameters
    ----------
    penetration : bool
        The tail responds to the gust at its own station; the α̇ (downwash-lag) terms see the
        gust rate [-].
    unsteady_lift : bool
        The wing's gust lift builds up as the Küssner/Sears function says [-].
    bending_mode : bool
        The wing's first bending mode adds to the fuselage motion [-].
    bending_frequency_hz : float
        Natural frequency of the mode [Hz].
    bending_damping_ratio : float or None
        Total in-flight damping ratio of the mode [-]; None: derived (structural + the model's
        aerodynamic damping) by :meth:`at_flight_condition`, which must then be called before
        :meth:`mode`.
    bending_structural_damping_ratio : float
        Structural part ζ_s of a derived damping [-].
    damping : BendingDamping or None
        The derivation at the flight condition, set by :meth:`at_flight_condition` (also beside
        a given ``bending_damping_ratio``, for comparison) [-].
    damping_source : {None, "derived", "scenario"}
        Set by :meth:`at_flight_condition`: whether ``bending_damping_ratio`` is the derived
        total or a given value [-].
    """

    penetration: bool = False
    unsteady_lift: bool = False
    bending_mode: bool = False
    bending_frequency_hz: float = 6.5
    bending_damping_ratio: float | None = None
    bending_structural_damping_ratio: float = STRUCTURAL_DAMPING_RATIO
    damping: BendingDamping | None = field(default=None, compare=False)
    damping_source: str | None = None

    def __post_init__(self):
        for name in ("penetration", "unsteady_lift", "bending_mode"):
            _checks.flag(name, getattr(self, name))
        _checks.positive("bending_frequency_hz", self.bending_frequency_hz)
        if self.bending_damping_ratio is not None:
            _checks.fraction("bending_damping_ratio", self.bending_damping_ratio)
        structural = _checks.non_negative(
            "bending_structural_damping_ratio", self.bending_structural_damping_ratio
        )
        if structural >= 1.0:
            raise ValueError(
                f"bending_structural_damping_ratio must be < 1; got {structural!r}"
            )
        if self.damping is not None and not isinstance(self.damping, BendingDamping):
            raise ValueError("damping must be a BendingDamping or None")
        if self.damping_source not in (None, "derived", "scenario"):
            raise ValueError(
                f"damping_source must be None, 'derived' or 'scenario'; got {self.damping_source!r}"
            )

    def at_flight_condition(
        self, air_density_kgpm3: float, tas_mps: float, data: AirframeData = QUEEN_AIR
    ) -> AirframeElements:
        """The same elements with the bending damping derived at a flight condition.

        Without a given ``bending_damping_ratio`` the derived total becomes it
        (``damping_source = "derived"``); a given one is kept (``"scenario"``) and the
        derivation is attached beside it.

        Parameters
        ----------
        air_density_kgpm3 : float
            Air density ρ [kg/m³].
        tas_mps : float
            True airspeed V [m/s].
        data : AirframeData
            Airplane data (planform, mean chord, wing lift slope) [-].
        """
        derived = derive_bending_damping(
            self._mode_with(data, self.bending_structural_damping_ratio),
            air_density_kgpm3,
            tas_mps,
            data.chord_m,
            data.wing_lift_slope_per_rad,
            unsteady=self.unsteady_lift,
            structural=self.bending_structural_damping_ratio,
        )
        if self.bending_damping_ratio is None or self.damping_source == "derived":
            return replace(
                self, bending_damping_ratio=derived.total, damping=derived, damping_source="derived"
            )
        return replace(self, damping=derived, damping_source="scenario")

    def _mode_with(self, data: AirframeData, damping_ratio: float) -> BendingMode:
        return BendingMode(
            frequency_hz=self.bending_frequency_hz,
            damping_ratio=damping_ratio,
            planform=data.planform,
        )

    def mode(self, data: AirframeData = QUEEN_AIR) -> BendingMode:
        """The bending mode at this frequency and damping, with the airplane's wing.

        Parameters
        ----------
        data : AirframeData
            Airplane data (its planform is used) [-].

        Raises
        ------
        ValueError
            When the damping is to be derived and :meth:`at_flight_condition` was not called.
        """
        if self.bending_damping_ratio is None:
            raise ValueError(
                "bending_damping_ratio is derived from the flight condition: call "
                "AirframeElements.at_flight_condition(air_density_kgpm3, tas_mps) first, or "
                "give a number"
            )
        return self._mode_with(data, self.bending_damping_ratio)

    def mode_shape(self, data: AirframeData = QUEEN_AIR) -> BendingMode:
        """The mode for its shape and mass model only (strip weights, participation).

        Its damping is the resolved one if known, else the structural part: do not use it for
        responses (:meth:`mode` is the one that responds).

        Parameters
        ----------
        data : AirframeData
            Airplane data [-].
        """
        damping = self.bending_damping_ratio
        return self._mode_with(
            data, damping if damping is not None else max(self.bending_structural_damping_ratio, 1e-6)
        )

    def to_dict(self) -> dict:
        """Plain dict for ``summary.json``."""
        out = {
            "penetration": self.penetration,
            "unsteady_lift": self.unsteady_lift,
            "bending_mode": self.bending_mode,
            "bending_frequency_hz": self.bending_frequency_hz,
            "bending_damping_ratio": self.bending_damping_ratio,
            "bending_damping_source": self.damping_source,
        }
        if self.damping is not None:
            out["bending_damping"] = self.damping.to_dict()
        return out
