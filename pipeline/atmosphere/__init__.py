"""Atmosphere: continuous turbulence models and synthesis, discrete gusts, altitude laws.

Entry points
------------
Spectra and correlations (:mod:`.spectra`): :func:`psd`, :func:`psd_hz`, :func:`correlation`,
:func:`integral_scale_m`, :func:`lateral_cross_psd`, :func:`lateral_coherency`.
MIL-F-8785C / MIL-HDBK-1797 altitude laws (:mod:`.altitude`): :func:`mil_scale_length_m`,
:func:`mil_sigma_mps`, :func:`exceedance_sigma_mps`.
Frozen-field synthesis (:mod:`.synthesis`, :mod:`.patchy`): :func:`synthesize` returning a
:class:`FrozenTurbulence` with ``.sample(x_m, y_m=0.0)``; :func:`interpolation_gain`,
:func:`default_margin_m`.
Airplane stations (:mod:`.stations`): :func:`track_layout`, :func:`default_dx_m`,
:func:`station_gusts`.
Discrete gusts (:mod:`.discrete`): :func:`one_minus_cosine`.

A flight at true airspeed V for T seconds, recorder step Δt::

    offsets = {"vane": 4.46, "wing": 0.0, "tail": -5.2}           # m, ahead of the CG
    layout = track_layout(T, V, offsets)
    field = synthesize("von_karman", sigma_w, L_w, layout.length_m,
                       default_dx_m(V, dt), seed, span_m=13.98, n_strips=8)
    cg_m = layout.cg_start_m + V * t_s                             # or ∫ TAS dt
    gusts = station_gusts(field, cg_m, offsets, strip_station="wing")
    gusts.gust_mps["vane"], gusts.gust_mps["wing"], gusts.span_mean_mps

σ and L from the altitude laws when not given: ``mil_sigma_mps(h, "moderate", "w")`` and
``mil_scale_length_m(h, "w", "von_karman")`` (8785C convention, like ``synthesize``'s default).
"""

from pipeline.lazy import public_face

# the public name → its module, imported on first use: resolving a scenario needs the altitude
# laws (numpy only), not the synthesis and its scipy
_HOMES = {
    "FrozenTurbulence": "pipeline.atmosphere.synthesis",
    "PatchModulation": "pipeline.atmosphere.patchy",
    "StationGusts": "pipeline.atmosphere.stations",
    "TrackLayout": "pipeline.atmosphere.stations",
    "correlation": "pipeline.atmosphere.spectra",
    "default_dx_m": "pipeline.atmosphere.stations",
    "default_margin_m": "pipeline.atmosphere.synthesis",
    "exceedance_sigma_mps": "pipeline.atmosphere.altitude",
    "integral_scale_m": "pipeline.atmosphere.spectra",
    "interpolation_gain": "pipeline.atmosphere.synthesis",
    "lateral_coherency": "pipeline.atmosphere.spectra",
    "lateral_cross_psd": "pipeline.atmosphere.spectra",
    "mil_scale_length_m": "pipeline.atmosphere.altitude",
    "mil_sigma_mps": "pipeline.atmosphere.altitude",
    "one_minus_cosine": "pipeline.atmosphere.discrete",
    "psd": "pipeline.atmosphere.spectra",
    "psd_hz": "pipeline.atmosphere.spectra",
    "station_gusts": "pipeline.atmosphere.stations",
    "synthesize": "pipeline.atmosphere.synthesis",
    "track_layout": "pipeline.atmosphere.stations",
}

__all__ = sorted(_HOMES)

__getattr__, __dir__ = public_face(__name__, _HOMES)
