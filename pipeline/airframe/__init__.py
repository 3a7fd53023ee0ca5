"""Airframe fidelity beyond rigid, quasi-steady JSBSim (issue 7; see ``docs/airframe.md``).

Stock JSBSim applies one gust at the CG: no penetration delay, no gust rate in the α̇ terms,
quasi-steady lift, a rigid airframe. This package adds, each switchable, and all computed from the
gust history before the flight where the physics allows (the gust is an open-loop input):

- gust penetration and downwash lag (:mod:`.hooks`),
- spanwise gust structure over the wing's strips and its rolling moment (:mod:`.planform`),
- Küssner/Sears unsteady gust lift as a rational filter (:mod:`.unsteady`),
- the wing's first bending mode, a post-processing of the flight's truth (:mod:`.bending`),
- the linear reference model of the complete airframe (:mod:`.reference`).

Nothing here imports JSBSim. A flight with the elements::

    elements = AirframeElements(penetration=True, unsteady_lift=True, bending_mode=True)
    elements = elements.at_flight_condition(air_density, V)  # derives the bending damping
    gusts = airframe_gusts(wing_ac, tail, dt, V, elements, wing_le_mps=wing_le,
                           strip_y_m=strips)              # before the flight
    GustInput(w_wing_up_mps=gusts.base_gust_mps, hooks=gusts.hooks)
    force = modal_force_n(elements.mode(), alpha_motion, gusts.modal_gust_mps, q_bar, V)
    bending = simulate_bending(elements.mode(), force, dt)   # after the flight
"""

from pipeline.airframe.bending import (
    STRUCTURAL_DAMPING_RATIO,
    BendingDamping,
    BendingMode,
    BendingResponse,
    cantilever_shape,
    derive_bending_damping,
    modal_force_n,
    simulate_bending,
)
from pipeline.airframe.hooks import AirframeGusts, airframe_gusts
from pipeline.airframe.model import HOOK_NAMES, QUEEN_AIR, AirframeData, AirframeElements
from pipeline.airframe.planform import (
    SpanLoading,
    WingPlanform,
    lift_weights,
    roll_weights,
    shape_weights,
    span_loading,
    strip_edges_m,
)
from pipeline.airframe.reference import (
    ReferenceResponse,
    ResponseComparison,
    RigidStepping,
    compare_response,
    reference_response,
)
from pipeline.airframe.unsteady import (
    KUSSNER_AMPLITUDES,
    KUSSNER_EXPONENTS,
    kussner_filter,
    kussner_filter_response,
    kussner_function,
    kussner_response,
    reduced_frequency,
    sears_function,
    theodorsen_function,
)

__all__ = [
    "HOOK_NAMES",
    "KUSSNER_AMPLITUDES",
    "KUSSNER_EXPONENTS",
    "QUEEN_AIR",
    "STRUCTURAL_DAMPING_RATIO",
    "AirframeData",
    "AirframeElements",
    "AirframeGusts",
    "BendingDamping",
    "BendingMode",
    "BendingResponse",
    "ReferenceResponse",
    "ResponseComparison",
    "RigidStepping",
    "SpanLoading",
    "WingPlanform",
    "airframe_gusts",
    "cantilever_shape",
    "compare_response",
    "derive_bending_damping",
    "kussner_filter",
    "kussner_filter_response",
    "kussner_function",
    "kussner_response",
    "lift_weights",
    "modal_force_n",
    "reduced_frequency",
    "reference_response",
    "roll_weights",
    "sears_function",
    "shape_weights",
    "simulate_bending",
    "span_loading",
    "strip_edges_m",
    "theodorsen_function",
]
