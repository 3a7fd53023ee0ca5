"""From the gust at the airplane's stations to what JSBSim is given: base gust and gust hooks.

JSBSim applies one vertical gust g (``atmosphere/gust-down-fps``) uniformly at the CG: it enters
α, so the whole airplane responds with C_Lα = 5.48 = a_w + a_t' (wing 4.76, tail 0.72) and
C_mα = −1.89, quasi-steadily, with the tail's share already reduced by the downwash factor:
a_t' = a_t (1 − ε'), a_t = a_t η S_t/S = 1.309, ε' = dε/dα = 0.45. Its α̇ terms
(C_Lα̇ = 2.5, C_mα̇ = −9.1, mostly downwash lag at the tail) see the body's α̇ only. The four gust
hooks add what that leaves out; each acts in the step it is written:

=============================== =========================== ==================================
hook                            JSBSim lift / moment        value written
=============================== =========================== ==================================
wing-alpha-correction-rad       4.76, −0.428 (lift at AC)   h_w = (w_e − g)/V
tail-alpha-correction-rad       0.72, −2.08 (lift at tail)  h_t = [(w_t − g) − ε'(w_e − g)] / ((1 − ε')V)
alphadot-rad_sec                2.5 c̄/2V, −9.1 c̄/2V         h_α̇ = ẇ_e / V
roll-moment-coefficient         C_l = 1.0 × value           h_l = Σ_k β_k w_k / V
=============================== =========================== ==================================

with g the base gust, w_e the gust the wing's lift responds to, w_t the gust at the tail.

Derivation (lift; the moments follow with each surface's arm). The intended gust lift is

    wing:  a_w w_e / V
    tail:  a_t [w_t − ε' w_e(t − τ_d)] / V ≈ a_t [w_t − ε' w_e] / V + ε' a_t τ_d ẇ_e / V

(the downwash at the tail is the wing's, produced τ_d = l/V earlier by the wing's actual gust
lift). JSBSim gives a_w g/V + a_t(1 − ε') g/V. The difference, written with the model's own
coefficients, is the table: the wing hook carries the wing's part, the tail hook the tail's own
gust and the downwash change (divided by 1 − ε' because the model's tail coefficient 0.72 has
that factor folded in), and the downwash-lag term is the model's α̇ derivative fed with the
gust-rate angle ẇ_e/V of the wing, where the downwash originates (no delay: the α̇ derivative is
itself the first-order expansion of the lag). Using the model's α̇ derivatives for the gust rate
keeps the model Galilean: a uniform vertical gust and the opposite body motion give the same
forces. For a uniform, quasi-steady gust (w_t = w_e = g) every hook is zero, so nothing is
counted twice. The expansion of the lag holds for ω τ_d ≪ 1 (τ_d = 0.071 s at 75 m/s).

What each element changes:

- base gust g: the lift-weighted span mean Σ λ_k w_k at the wing's AC (the centreline without
  strips), quasi-steady.
- penetration: w_t = the centreline gust at the tail station (else w_t = g) and h_α̇ = ẇ_e/V
  (else 0). ẇ is formed by central differences on the step grid.
- unsteady lift: w_e = the Küssner-filtered span mean at the leading edge (else w_e = g); the
  downwash then follows the lagged lift (the ε' term of h_t).
- spanwise: g, w_e and the bending input are weighted over the strips; the rolling moment of the
  antisymmetric part is h_l (weights :func:`pipeline.airframe.planform.roll_weights`). The vane
  still samples the centreline.

Hooks of elements that are off are not written at all, so with every element off the flight is
exactly the stock JSBSim one.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from pipeline.airframe import _checks
from pipeline.airframe.model import QUEEN_AIR, AirframeData, AirframeElements
from pipeline.airframe.planform import lift_weights, roll_weights
from pipeline.airframe.unsteady import kussner_filter

if TYPE_CHECKING:
    from matplotlib.figure import Figure


@dataclass(frozen=True, eq=False)
class AirframeGusts:
    """The gust inputs of one flight: JSBSim's base gust, the hooks and the bending input.

    Attributes
    ----------
    dt_s : float
        Time step [s].
    tas_mps : float
        True airspeed used for the gust angles [m/s].
    base_gust_mps : numpy.ndarray
        g, the gust JSBSim applies at the CG (``GustInput.w_wing_up_mps``) [m/s].
    wing_gust_mps : numpy.ndarray
        w_e, the gust whose quasi-steady lift equals the wing's gust lift [m/s].
    tail_gust_mps : numpy.ndarray
        w_t, the gust the tail responds to [m/s].
    modal_gust_mps : numpy.ndarray
        G_φ = Σ μ_k w_k, the bending mode's gust input (Küssner-lagged with unsteady lift) [m/s].
    hooks : dict of str to numpy.ndarray
        Values of the enabled gust hooks per step (``GustInput.hooks``) [rad, rad/s or -].
    lift_weights : numpy.ndarray
        λ_k of the strips (``[1.0]`` without strips) [-].
    modal_weights : numpy.ndarray
        μ_k of the strips [-].
    """

    dt_s: float
    tas_mps: float
    base_gust_mps: np.ndarray
    wing_gust_mps: np.ndarray
    tail_gust_mps: np.ndarray
    modal_gust_mps: np.ndarray
    hooks: dict
    lift_weights: np.ndarray
    modal_weights: np.ndarray

    def to_pandas(self) -> pd.DataFrame:
        """Time histories.

        Returns
        -------
        pandas.DataFrame
            ``t_s`` from 0, ``base_gust_mps``, ``wing_gust_mps``, ``tail_gust_mps``,
            ``modal_gust_mps`` and ``hook_<name>`` per enabled hook.
        """
        table = {
            "t_s": np.arange(self.base_gust_mps.size) * self.dt_s,
            "base_gust_mps": self.base_gust_mps,
            "wing_gust_mps": self.wing_gust_mps,
            "tail_gust_mps": self.tail_gust_mps,
            "modal_gust_mps": self.modal_gust_mps,
        }
        for name, values in self.hooks.items():
            table[f"hook_{name}"] = values
        return pd.DataFrame(table)

    def plot(self) -> Figure:
        """Gusts and hook values against time.

        Returns
        -------
        matplotlib.figure.Figure
            The figure (not shown).
        """
        from matplotlib.figure import Figure

        table = self.to_pandas()
        figure = Figure(figsize=(9, 5))
        top, bottom = figure.subplots(2, 1, sharex=True)
        for name in ("base_gust_mps", "wing_gust_mps", "tail_gust_mps"):
            top.plot(table["t_s"], table[name], linewidth=0.7, label=name)
        top.set_ylabel("gust [m/s]")
        top.legend(fontsize="small")
        for name in self.hooks:
            bottom.plot(table["t_s"], table[f"hook_{name}"], linewidth=0.7, label=name)
        bottom.set_ylabel("hook value")
        bottom.set_xlabel("t [s]")
        if self.hooks:
            bottom.legend(fontsize="small")
        return figure


def airframe_gusts(
    wing_ac_mps,
    tail_mps,
    dt_s: float,
    tas_mps: float,
    elements: AirframeElements,
    data: AirframeData = QUEEN_AIR,
    wing_le_mps=None,
    strip_y_m=None,
) -> AirframeGusts:
    """Base gust, gust hooks and bending input from the gust at the stations (module notes).

    Parameters
    ----------
    wing_ac_mps : array_like
        Gust at the wing's aerodynamic centre per step: shape (n,) on the centreline or
        (n, n_strips) over spanwise strips [m/s].
    tail_mps : array_like
        Centreline gust at the tail's station per step, shape (n,) [m/s].
    dt_s : float
        Time step [s].
    tas_mps : float
        True airspeed V [m/s].
    elements : AirframeElements
        Which elements are on [-].
    data : AirframeData
        Airplane data [-].
    wing_le_mps : array_like, optional
        Gust at the wing's leading-edge station, same shape as ``wing_ac_mps``; required with
        ``elements.unsteady_lift`` [m/s].
    strip_y_m : array_like, optional
        Strip centres, required when ``wing_ac_mps`` is 2-D [m].

    Returns
    -------
    AirframeGusts
        The flight stage's inputs.
    """
    if not isinstance(elements, AirframeElements):
        raise ValueError("elements must be an AirframeElements")
    if not isinstance(data, AirframeData):
        raise ValueError("data must be an AirframeData")
    ac = _checks.finite_array("wing_ac_mps", wing_ac_mps, ndim=(1, 2))
    tail = _checks.finite_array("tail_mps", tail_mps, ndim=(1,))
    if tail.shape[0] != ac.shape[0]:
        raise ValueError("tail_mps and wing_ac_mps must have the same number of steps")
    dt = _checks.positive("dt_s", dt_s)
    tas = _checks.positive("tas_mps", tas_mps)
    mode = elements.mode_shape(data)  # its weights; the response is simulated later
    if ac.ndim == 2:
        if strip_y_m is None:
            raise ValueError("strip_y_m is required when wing_ac_mps holds strips")
        strips = np.asarray(strip_y_m, dtype=float)
        if strips.shape != (ac.shape[1],):
            raise ValueError(f"strip_y_m must hold {ac.shape[1]} strip centres")
        lift = lift_weights(data.planform, strips)
        modal = mode.strip_weights(strips)
        roll = roll_weights(data.planform, strips, data.roll_damping_per_rad)
        spanwise = ac.shape[1] > 1
    else:
        lift = np.array([1.0])
        modal = np.array([mode.lift_participation])
        roll = np.array([0.0])
        spanwise = False
        ac = ac[:, None]

    def weighted(values, weights):
        return values @ weights

    base = weighted(ac, lift)
    if elements.unsteady_lift:
        if wing_le_mps is None:
            raise ValueError("wing_le_mps is required with unsteady_lift")
        le = _checks.finite_array("wing_le_mps", wing_le_mps, ndim=(1, 2))
        le = le if le.ndim == 2 else le[:, None]
        if le.shape != ac.shape:
            raise ValueError("wing_le_mps must have the shape of wing_ac_mps")
        felt = kussner_filter(le, dt, tas, data.chord_m)
    else:
        felt = ac
    wing = weighted(felt, lift) if elements.unsteady_lift else base
    tail_felt = tail if elements.penetration else base
    hooks = {}
    if elements.unsteady_lift:
        hooks["wing_alpha_correction_rad"] = (wing - base) / tas
    if elements.unsteady_lift or elements.penetration:
        downwash = data.downwash_gradient
        hooks["tail_alpha_correction_rad"] = ((tail_felt - base) - downwash * (wing - base)) / (
            (1.0 - downwash) * tas
        )
    if elements.penetration:
        rate = np.gradient(wing, dt) if wing.size > 1 else np.zeros_like(wing)
        hooks["alphadot_rad_s"] = rate / tas
    if spanwise:
        hooks["roll_moment_coefficient"] = weighted(felt, roll) / tas
    return AirframeGusts(
        dt_s=dt,
        tas_mps=tas,
        base_gust_mps=base,
        wing_gust_mps=wing,
        tail_gust_mps=np.array(tail_felt, dtype=float),
        modal_gust_mps=weighted(felt, modal),
        hooks=hooks,
        lift_weights=lift,
        modal_weights=modal,
    )
