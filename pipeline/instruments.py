"""Flight-test instruments of TR-89: nose-boom vane, rate gyro, accelerometer and the recorder.

TR-89 never saw the gust. It saw the angle of a potentiometer vane at the tip of a nose boom
(l = 4.46 m ahead of the CG), a pitch rate and a CG vertical acceleration, low-passed against
engine vibration and written to magnetic tape. This module turns the flight stage's truth into
those tape channels, sampled at the recorder rate:

    truth (any uniform rate ≥ recorder), cubic spline between its samples
      ├─ vane:  local flow angle at the boom tip × (1 + upwash) → 2nd-order vane → + noise
      ├─ gyro:  q → 2nd-order gyro → scale factor, bias, noise
      └─ accel: specific-force increment + engine vibration → 2nd-order accel → scale, bias,
                noise
      └─ anti-vibration low-pass (analog) → sample (per-channel delay) → quantise

Two implementations of the analog parts (``measure(..., analog=...)``):

- ``'exact'`` (default): every chain is linear after its input, so each runs as its exact
  discrete equivalent on the truth's own steps, for the input the cubic spline makes between
  samples (matrix exponential of the chain augmented with the cubic's basis), and is read at the
  recorder instants, a channel delay included, without a fine grid. The pointwise nonlinear
  inputs (the flow angle's arctan, the gravity tilt's cosines) are evaluated at the truth samples
  and splined. The engine vibration is computed, not simulated: each line leaves the chain as
  |H| and ∠H at its instantaneous frequency (plus the first chirp correction), sampled at the
  instants, where it aliases; the filters' start-up is an initial state. The noise is evaluated
  at the instants only.
- ``'fine_grid'``: the reference, independent of it: the truth interpolated to a fine grid
  (default ≥ 4 kHz, a multiple of the recorder), the analog prototypes discretised there by the
  bilinear transform (warping ≈ (πf/F)²/3: 0.2 % at 100 Hz) and sampled. The two agree to that
  warping (``tests/test_instruments_exact.py``).

Either way a vibration line above the recorder's Nyquist frequency is attenuated by the low-pass
first and aliases only by what leaks through. The high-pass of TR-89 Fig. 3 sat after the analog
computer, before A-D; it is part of the reconstruction (:mod:`pipeline.reconstruct`) and lives
in the spec only so presets set it (see ``docs/instruments.md``).

Sign conventions: body axes (z down, q nose-up positive, α nose-up positive); gust and
``accel_up_mps2`` positive up.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal, NamedTuple

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

if TYPE_CHECKING:
    import pandas as pd

# scipy and pandas are imported where the measurement needs them: a scenario's instruments
# section validates without them (``gustpipe validate`` starts at once).

STANDARD_GRAVITY_MPS2 = 9.80665

#: Truth columns :func:`measure` reads (the flight stage writes more).
TRUTH_COLUMNS = (
    "t_s",
    "u_body_mps",
    "w_body_mps",
    "q_true_radps",
    "theta_true_rad",
    "phi_rad",
    "w_gust_vane_true_mps",
    "accel_up_true_mps2",
    "engine_rpm",
)

#: Columns of the measured (tape) record returned by :func:`measure`.
MEASURED_COLUMNS = ("t_s", "alpha_vane_rad", "q_radps", "accel_up_mps2")

#: Smallest internal (analog-simulation) rate [Hz] chosen by default.
MIN_INTERNAL_RATE_HZ = 4000.0

# Allowed range of every numeric spec field: (low, high, low end inclusive). One table for the
# dataclass checks and the pydantic config, so the two cannot disagree.
_LIMITS: dict[str, tuple[float, float, bool]] = {
    "vane_arm_m": (0.0, 20.0, True),
    "vane_upwash_factor": (-0.5, 1.0, True),
    "vane_natural_frequency_hz": (0.0, 1000.0, False),
    "vane_damping_ratio": (0.0, 5.0, False),
    "vane_noise_asd_rad_rthz": (0.0, 1.0e-2, True),
    "gyro_natural_frequency_hz": (0.0, 1000.0, False),
    "gyro_damping_ratio": (0.0, 5.0, False),
    "gyro_noise_asd_radps_rthz": (0.0, 0.1, True),
    "gyro_bias_radps": (-0.1, 0.1, True),
    "gyro_scale_factor_error": (-0.5, 0.5, True),
    "accel_natural_frequency_hz": (0.0, 1000.0, False),
    "accel_damping_ratio": (0.0, 5.0, False),
    "accel_noise_asd_mps2_rthz": (0.0, 1.0, True),
    "accel_bias_mps2": (-5.0, 5.0, True),
    "accel_scale_factor_error": (-0.5, 0.5, True),
    "propeller_gear_ratio": (0.0, 2.0, False),
    "propeller_blade_count": (1, 8, True),
    "vibration_shaft_amplitude_mps2": (0.0, 50.0, True),
    "vibration_blade_amplitude_mps2": (0.0, 50.0, True),
    "lowpass_order": (1, 10, True),
    "lowpass_corner_hz": (0.0, 1000.0, False),
    "highpass_order": (1, 4, True),
    "highpass_corner_hz": (0.0, 5.0, False),
    "quantisation_bits": (2, 24, True),
    "alpha_full_scale_rad": (0.0, math.pi, False),
    "q_full_scale_radps": (0.0, 10.0, False),
    "accel_full_scale_mps2": (0.0, 200.0, False),
    "alpha_delay_s": (-0.1, 0.1, True),
    "q_delay_s": (-0.1, 0.1, True),
    "accel_delay_s": (-0.1, 0.1, True),
}
_INT_FIELDS = ("propeller_blade_count", "lowpass_order", "highpass_order", "quantisation_bits")
# Fields whose value None switches the effect off.
_OPTIONAL_FIELDS = (
    "vane_natural_frequency_hz",
    "gyro_natural_frequency_hz",
    "accel_natural_frequency_hz",
    "lowpass_corner_hz",
    "highpass_corner_hz",
    "quantisation_bits",
)

#: Instrument effects and the spec fields that carry each (switching an effect off copies these
#: fields from the ``ideal`` preset, switching it on copies them from ``tr89``).
EFFECT_FIELDS: dict[str, tuple[str, ...]] = {
    "vane_dynamics": ("vane_natural_frequency_hz", "vane_damping_ratio"),
    "upwash": ("vane_upwash_factor",),
    "vane_noise": ("vane_noise_asd_rad_rthz",),
    "gyro_dynamics": ("gyro_natural_frequency_hz", "gyro_damping_ratio"),
    "gyro_noise": ("gyro_noise_asd_radps_rthz",),
    "gyro_bias": ("gyro_bias_radps",),
    "gyro_scale": ("gyro_scale_factor_error",),
    "accel_dynamics": ("accel_natural_frequency_hz", "accel_damping_ratio"),
    "accel_noise": ("accel_noise_asd_mps2_rthz",),
    "accel_bias": ("accel_bias_mps2",),
    "accel_scale": ("accel_scale_factor_error",),
    "accel_gravity": ("accel_senses_gravity",),
    "vibration": (
        "vibration_shaft_amplitude_mps2",
        "vibration_blade_amplitude_mps2",
        "propeller_gear_ratio",
        "propeller_blade_count",
    ),
    "lowpass": ("lowpass_corner_hz", "lowpass_order", "lowpass_kind"),
    "highpass": ("highpass_corner_hz", "highpass_order"),
    "quantisation": (
        "quantisation_bits",
        "alpha_full_scale_rad",
        "q_full_scale_radps",
        "accel_full_scale_mps2",
    ),
    "channel_delay": ("alpha_delay_s", "q_delay_s", "accel_delay_s"),
}

# The fields that decide whether an effect is on (the others only shape it): the first field, or
# the listed ones.
_EFFECT_SWITCHES = {name: fields[:1] for name, fields in EFFECT_FIELDS.items()} | {
    "vibration": ("vibration_shaft_amplitude_mps2", "vibration_blade_amplitude_mps2"),
    "channel_delay": ("alpha_delay_s", "q_delay_s", "accel_delay_s"),
}

EffectName = Literal[
    "vane_dynamics",
    "upwash",
    "vane_noise",
    "gyro_dynamics",
    "gyro_noise",
    "gyro_bias",
    "gyro_scale",
    "accel_dynamics",
    "accel_noise",
    "accel_bias",
    "accel_scale",
    "accel_gravity",
    "vibration",
    "lowpass",
    "highpass",
    "quantisation",
    "channel_delay",
]


def _check_range(name: str, value) -> None:
    low, high, low_inclusive = _LIMITS[name]
    if name in _INT_FIELDS:
        if isinstance(value, bool) or not isinstance(value, int | np.integer):
            raise ValueError(f"{name} must be an integer, got {value!r}")
    elif isinstance(value, bool) or not isinstance(value, int | float | np.number):
        raise ValueError(f"{name} must be a number, got {value!r}")
    above = value >= low if low_inclusive else value > low
    if not (above and value <= high and math.isfinite(value)):
        bracket = "[" if low_inclusive else "("
        raise ValueError(f"{name} must be in {bracket}{low:g}, {high:g}], got {value!r}")


@dataclass(frozen=True)
class HighpassSpec:
    """Drift-removal high-pass filter (TR-89 Fig. 3): a Butterworth high-pass.

    Parameters
    ----------
    order : int
        Filter order, 1–4 [-].
    corner_hz : float
        −3 dB corner frequency, in (0, 5] [Hz].
    zero_phase : bool
        False: causal, as the analog filter TR-89 had (started in steady state on the first
        sample). True: forward–backward (zero phase, squared magnitude) after removing the
        record's linear trend, the offline choice of :func:`pipeline.reconstruct.reconstruct_full`.
    """

    order: int = 2
    corner_hz: float = 0.1
    zero_phase: bool = False

    def __post_init__(self):
        _check_range("highpass_order", self.order)
        _check_range("highpass_corner_hz", self.corner_hz)
        if not isinstance(self.zero_phase, bool):
            raise ValueError(f"zero_phase must be True or False, got {self.zero_phase!r}")

    def sos(self, sample_rate_hz: float) -> np.ndarray:
        """Digital second-order sections at a sample rate.

        Parameters
        ----------
        sample_rate_hz : float
            Sample rate of the signal to filter [Hz].
        """
        if not sample_rate_hz > 2.0 * self.corner_hz:
            raise ValueError(f"sample_rate_hz must exceed 2·corner_hz, got {sample_rate_hz}")
        from scipy import signal

        return signal.butter(
            self.order, self.corner_hz, btype="highpass", fs=sample_rate_hz, output="sos"
        )

    def to_dict(self) -> dict:
        """Plain dict for summary.json."""
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class InstrumentSpec:
    """Resolved instrumentation: every parameter of every effect, SI units.

    Build it from a preset (:func:`preset`) or from the scenario's ``instruments:`` section
    (:meth:`InstrumentsConfig.resolve`); change fields with :func:`dataclasses.replace` (the
    ranges are checked again). ``None`` in a natural frequency, corner or bit count, and zero in a
    noise, bias, scale error, amplitude or delay, switch that effect off.

    Parameters
    ----------
    vane_arm_m : float
        Vane (boom tip) ahead of the CG; must match the flight stage's vane station [m].
    vane_upwash_factor : float
        Wing/fuselage upwash at the boom tip ε: the vane sees (1 + ε)·α_local [-].
    vane_natural_frequency_hz : float or None
        Undamped natural frequency of the vane's 2nd-order response; None: no dynamics [Hz].
    vane_damping_ratio : float
        Damping ratio of the vane [-].
    vane_noise_asd_rad_rthz : float
        Potentiometer noise, one-sided amplitude spectral density, white to the recorder's
        Nyquist frequency [rad/√Hz].
    gyro_natural_frequency_hz : float or None
        Rate-gyro natural frequency; None: no dynamics [Hz].
    gyro_damping_ratio : float
        Rate-gyro damping ratio [-].
    gyro_noise_asd_radps_rthz : float
        Gyro noise amplitude spectral density [rad/s/√Hz].
    gyro_bias_radps : float
        Gyro null offset left after the pre-flight zero [rad/s].
    gyro_scale_factor_error : float
        Relative gyro calibration error: reads (1 + e)·q [-].
    accel_natural_frequency_hz : float or None
        Accelerometer natural frequency; None: no dynamics [Hz].
    accel_damping_ratio : float
        Accelerometer damping ratio [-].
    accel_noise_asd_mps2_rthz : float
        Accelerometer noise amplitude spectral density [m/s²/√Hz].
    accel_bias_mps2 : float
        Accelerometer zero offset left after the in-flight 1 g zero [m/s²].
    accel_scale_factor_error : float
        Relative accelerometer calibration error [-].
    accel_senses_gravity : bool
        True: the accelerometer reads specific force, so pitch and roll changes add
        g·(cosθ cosφ − cosθ₀ cosφ₀) to the increment (θ₀, φ₀: first truth sample) [-].
    propeller_gear_ratio : float
        Propeller to crankshaft speed ratio [-].
    propeller_blade_count : int
        Blades per propeller [-].
    vibration_shaft_amplitude_mps2 : float
        Floor vibration at the crankshaft frequency engine_rpm/60, amplitude [m/s²].
    vibration_blade_amplitude_mps2 : float
        Floor vibration at the blade-passing frequency, amplitude [m/s²].
    lowpass_kind : {'butterworth', 'bessel'}
        Anti-vibration low-pass type (TR-89 Fig. 2) [-].
    lowpass_order : int
        Low-pass order [-].
    lowpass_corner_hz : float or None
        Low-pass −3 dB corner; None: no low-pass [Hz].
    highpass_order : int
        Drift high-pass order (TR-89 Fig. 3, used by the reconstruction) [-].
    highpass_corner_hz : float or None
        Drift high-pass corner; None: none, the record mean is removed instead [Hz].
    quantisation_bits : int or None
        A-D word length; None: no quantisation [-].
    alpha_full_scale_rad : float
        A-D full scale ±FS of the vane channel [rad].
    q_full_scale_radps : float
        A-D full scale of the pitch-rate channel [rad/s].
    accel_full_scale_mps2 : float
        A-D full scale of the acceleration channel [m/s²].
    alpha_delay_s, q_delay_s, accel_delay_s : float
        Channel time misalignment: the sample stamped t holds the signal at t − delay [s].
    """

    vane_arm_m: float = 4.46
    vane_upwash_factor: float = 0.10
    vane_natural_frequency_hz: float | None = 20.0
    vane_damping_ratio: float = 0.65
    vane_noise_asd_rad_rthz: float = 2.0e-5
    gyro_natural_frequency_hz: float | None = 25.0
    gyro_damping_ratio: float = 0.6
    gyro_noise_asd_radps_rthz: float = 1.7e-4
    gyro_bias_radps: float = 3.5e-4
    gyro_scale_factor_error: float = 0.01
    accel_natural_frequency_hz: float | None = 30.0
    accel_damping_ratio: float = 0.7
    accel_noise_asd_mps2_rthz: float = 2.0e-3
    accel_bias_mps2: float = 0.02
    accel_scale_factor_error: float = 0.01
    accel_senses_gravity: bool = True
    propeller_gear_ratio: float = 0.75
    propeller_blade_count: int = 3
    vibration_shaft_amplitude_mps2: float = 0.5
    vibration_blade_amplitude_mps2: float = 1.0
    lowpass_kind: Literal["butterworth", "bessel"] = "butterworth"
    lowpass_order: int = 4
    lowpass_corner_hz: float | None = 20.0
    highpass_order: int = 2
    highpass_corner_hz: float | None = 0.1
    quantisation_bits: int | None = 12
    alpha_full_scale_rad: float = 0.35
    q_full_scale_radps: float = 0.35
    accel_full_scale_mps2: float = 19.6
    alpha_delay_s: float = 0.0
    q_delay_s: float = 0.0
    accel_delay_s: float = 0.0

    def __post_init__(self):
        for name in _LIMITS:
            value = getattr(self, name)
            if value is None and name in _OPTIONAL_FIELDS:
                continue
            _check_range(name, value)
        if self.lowpass_kind not in ("butterworth", "bessel"):
            raise ValueError(
                f"lowpass_kind must be 'butterworth' or 'bessel', got {self.lowpass_kind!r}"
            )
        if not isinstance(self.accel_senses_gravity, bool):
            raise ValueError(
                f"accel_senses_gravity must be True or False, got {self.accel_senses_gravity!r}"
            )

    @property
    def highpass(self) -> HighpassSpec | None:
        """The drift high-pass (causal, as TR-89's analog filter), or None."""
        if self.highpass_corner_hz is None:
            return None
        return HighpassSpec(order=self.highpass_order, corner_hz=self.highpass_corner_hz)

    def vane_zpk(self):
        """Analog vane response (zeros, poles [rad/s], gain), or None without dynamics."""
        return _second_order_zpk(self.vane_natural_frequency_hz, self.vane_damping_ratio)

    def gyro_zpk(self):
        """Analog rate-gyro response (zeros, poles [rad/s], gain), or None."""
        return _second_order_zpk(self.gyro_natural_frequency_hz, self.gyro_damping_ratio)

    def accel_zpk(self):
        """Analog accelerometer response (zeros, poles [rad/s], gain), or None."""
        return _second_order_zpk(self.accel_natural_frequency_hz, self.accel_damping_ratio)

    def lowpass_zpk(self):
        """Analog anti-vibration low-pass (zeros, poles [rad/s], gain), or None."""
        if self.lowpass_corner_hz is None:
            return None
        from scipy import signal

        corner_radps = 2.0 * np.pi * self.lowpass_corner_hz
        if self.lowpass_kind == "bessel":
            return signal.bessel(
                self.lowpass_order, corner_radps, analog=True, output="zpk", norm="mag"
            )
        return signal.butter(self.lowpass_order, corner_radps, analog=True, output="zpk")

    def vibration_frequencies_hz(self, engine_rpm: float) -> tuple[float, float]:
        """Shaft and blade-passing frequencies at an engine speed.

        Parameters
        ----------
        engine_rpm : float
            Crankshaft speed [rpm].

        Returns
        -------
        tuple of float
            (crankshaft frequency, propeller blade-passing frequency) [Hz].
        """
        shaft_hz = engine_rpm / 60.0
        return shaft_hz, shaft_hz * self.propeller_gear_ratio * self.propeller_blade_count

    def effects_on(self) -> tuple[str, ...]:
        """Names of the effects (:data:`EFFECT_FIELDS`) whose values differ from ``ideal``."""
        return tuple(
            name
            for name, switches in _EFFECT_SWITCHES.items()
            if any(getattr(self, f) != getattr(IDEAL, f) for f in switches)
        )

    def with_effects(self, *, on=(), off=(), source: InstrumentSpec | None = None):
        """A copy with effects switched on (values from ``source``) or off (values from ideal).

        Parameters
        ----------
        on : iterable of str
            Effects to take from ``source`` [-].
        off : iterable of str
            Effects to set to the ``ideal`` preset's values [-].
        source : InstrumentSpec or None
            Where switched-on values come from; None: the ``tr89`` preset.
        """
        on, off = tuple(on), tuple(off)
        unknown = sorted(set(on + off) - set(EFFECT_FIELDS))
        if unknown:
            raise ValueError(f"unknown effect(s) {unknown}; allowed: {sorted(EFFECT_FIELDS)}")
        both = sorted(set(on) & set(off))
        if both:
            raise ValueError(f"effect(s) {both} cannot be both switched on and off")
        source = TR89 if source is None else source
        changes = {}
        for name in on:
            changes.update({f: getattr(source, f) for f in EFFECT_FIELDS[name]})
        for name in off:
            changes.update({f: getattr(IDEAL, f) for f in EFFECT_FIELDS[name]})
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        """Plain dict for summary.json / scenario echo."""
        return dataclasses.asdict(self)


def _second_order_zpk(natural_frequency_hz: float | None, damping_ratio: float):
    if natural_frequency_hz is None:
        return None
    from scipy import signal

    omega = 2.0 * np.pi * natural_frequency_hz
    zeros, poles, gain = signal.tf2zpk([omega**2], [1.0, 2.0 * damping_ratio * omega, omega**2])
    return zeros, poles, gain


#: TR-89 installation (the default): see docs/instruments.md for the reasons of every value.
TR89 = InstrumentSpec()

#: Perfect sensors, no filters, no installation effects, same sampling.
IDEAL = InstrumentSpec(
    vane_upwash_factor=0.0,
    vane_natural_frequency_hz=None,
    vane_noise_asd_rad_rthz=0.0,
    gyro_natural_frequency_hz=None,
    gyro_noise_asd_radps_rthz=0.0,
    gyro_bias_radps=0.0,
    gyro_scale_factor_error=0.0,
    accel_natural_frequency_hz=None,
    accel_noise_asd_mps2_rthz=0.0,
    accel_bias_mps2=0.0,
    accel_scale_factor_error=0.0,
    accel_senses_gravity=False,
    vibration_shaft_amplitude_mps2=0.0,
    vibration_blade_amplitude_mps2=0.0,
    lowpass_corner_hz=None,
    highpass_corner_hz=None,
    quantisation_bits=None,
)

_PRESETS = {"tr89": TR89, "ideal": IDEAL}


def preset(name: str) -> InstrumentSpec:
    """The instrument spec of a named preset.

    Parameters
    ----------
    name : {'tr89', 'ideal'}
        Preset name [-].
    """
    if name not in _PRESETS:
        raise ValueError(f"preset must be one of {sorted(_PRESETS)}, got {name!r}")
    return _PRESETS[name]


def _field(name: str, description: str):
    low, high, low_inclusive = _LIMITS[name]
    lower = {"ge": low} if low_inclusive else {"gt": low}
    return Field(None, le=high, description=description, **lower)


class InstrumentsConfig(BaseModel):
    """The scenario's ``instruments:`` section.

    ``preset`` picks the base spec; ``enable`` / ``disable`` switch whole effects on (values from
    ``tr89``) or off (values from ``ideal``); every other key, when given, overrides one field of
    :class:`InstrumentSpec` (None: keep the preset's value). :meth:`resolve` applies them in that
    order. Unknown keys and out-of-range values are rejected.
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    preset: Literal["tr89", "ideal"] = "tr89"
    enable: tuple[EffectName, ...] = ()
    disable: tuple[EffectName, ...] = ()
    vane_arm_m: float | None = _field("vane_arm_m", "Vane ahead of the CG [m].")
    vane_upwash_factor: float | None = _field("vane_upwash_factor", "Upwash ε at the vane [-].")
    vane_natural_frequency_hz: float | None = _field(
        "vane_natural_frequency_hz", "Vane natural frequency [Hz]."
    )
    vane_damping_ratio: float | None = _field("vane_damping_ratio", "Vane damping ratio [-].")
    vane_noise_asd_rad_rthz: float | None = _field(
        "vane_noise_asd_rad_rthz", "Vane noise density [rad/√Hz]."
    )
    gyro_natural_frequency_hz: float | None = _field(
        "gyro_natural_frequency_hz", "Gyro natural frequency [Hz]."
    )
    gyro_damping_ratio: float | None = _field("gyro_damping_ratio", "Gyro damping ratio [-].")
    gyro_noise_asd_radps_rthz: float | None = _field(
        "gyro_noise_asd_radps_rthz", "Gyro noise density [rad/s/√Hz]."
    )
    gyro_bias_radps: float | None = _field("gyro_bias_radps", "Gyro bias [rad/s].")
    gyro_scale_factor_error: float | None = _field(
        "gyro_scale_factor_error", "Gyro scale-factor error [-]."
    )
    accel_natural_frequency_hz: float | None = _field(
        "accel_natural_frequency_hz", "Accelerometer natural frequency [Hz]."
    )
    accel_damping_ratio: float | None = _field(
        "accel_damping_ratio", "Accelerometer damping ratio [-]."
    )
    accel_noise_asd_mps2_rthz: float | None = _field(
        "accel_noise_asd_mps2_rthz", "Accelerometer noise density [m/s²/√Hz]."
    )
    accel_bias_mps2: float | None = _field("accel_bias_mps2", "Accelerometer bias [m/s²].")
    accel_scale_factor_error: float | None = _field(
        "accel_scale_factor_error", "Accelerometer scale-factor error [-]."
    )
    accel_senses_gravity: bool | None = Field(
        None, description="Accelerometer reads specific force (gravity projection) [-]."
    )
    propeller_gear_ratio: float | None = _field(
        "propeller_gear_ratio", "Propeller/crankshaft speed ratio [-]."
    )
    propeller_blade_count: int | None = _field("propeller_blade_count", "Blades per propeller [-].")
    vibration_shaft_amplitude_mps2: float | None = _field(
        "vibration_shaft_amplitude_mps2", "Shaft-frequency vibration amplitude [m/s²]."
    )
    vibration_blade_amplitude_mps2: float | None = _field(
        "vibration_blade_amplitude_mps2", "Blade-passing vibration amplitude [m/s²]."
    )
    lowpass_kind: Literal["butterworth", "bessel"] | None = None
    lowpass_order: int | None = _field("lowpass_order", "Anti-vibration low-pass order [-].")
    lowpass_corner_hz: float | None = _field("lowpass_corner_hz", "Low-pass corner [Hz].")
    highpass_order: int | None = _field("highpass_order", "Drift high-pass order [-].")
    highpass_corner_hz: float | None = _field("highpass_corner_hz", "High-pass corner [Hz].")
    quantisation_bits: int | None = _field("quantisation_bits", "A-D word length [-].")
    alpha_full_scale_rad: float | None = _field("alpha_full_scale_rad", "Vane full scale [rad].")
    q_full_scale_radps: float | None = _field("q_full_scale_radps", "Gyro full scale [rad/s].")
    accel_full_scale_mps2: float | None = _field(
        "accel_full_scale_mps2", "Accelerometer full scale [m/s²]."
    )
    alpha_delay_s: float | None = _field("alpha_delay_s", "Vane channel delay [s].")
    q_delay_s: float | None = _field("q_delay_s", "Gyro channel delay [s].")
    accel_delay_s: float | None = _field("accel_delay_s", "Accelerometer channel delay [s].")

    @model_validator(mode="after")
    def _resolvable(self) -> InstrumentsConfig:
        self.resolve()
        return self

    def resolve(self) -> InstrumentSpec:
        """The frozen :class:`InstrumentSpec` this section describes."""
        overrides = {
            name: value
            for name, value in self
            if name not in ("preset", "enable", "disable") and value is not None
        }
        for effect in self.disable:
            clash = sorted(set(EFFECT_FIELDS[effect]) & set(overrides))
            if clash:
                raise ValueError(f"{clash[0]}: set although effect '{effect}' is disabled")
        spec = preset(self.preset).with_effects(on=self.enable, off=self.disable)
        return dataclasses.replace(spec, **overrides)


# --------------------------------------------------------------------------- analog simulation


def analog_response(zpk, frequency_hz) -> np.ndarray:
    """Complex frequency response of an analog (zeros, poles [rad/s], gain) system.

    Parameters
    ----------
    zpk : tuple or None
        Analog zeros, poles [rad/s] and gain, as from :meth:`InstrumentSpec.lowpass_zpk`; None is
        a unit response.
    frequency_hz : array_like
        Frequencies [Hz].

    Returns
    -------
    numpy.ndarray
        H(i·2πf) [-].
    """
    frequency_hz = np.asarray(frequency_hz, dtype=float)
    if zpk is None:
        return np.ones_like(frequency_hz, dtype=complex)
    from scipy import signal

    zeros, poles, gain = zpk
    _, response = signal.freqs_zpk(zeros, poles, gain, worN=2.0 * np.pi * frequency_hz)
    return np.asarray(response, dtype=complex)


def analog_filter(values, zpk, rate_hz: float) -> np.ndarray:
    """Simulate an analog filter on a finely sampled signal, started in steady state.

    The analog prototype is discretised with the bilinear transform; keep ``rate_hz`` well above
    every frequency of interest (the warping at f is ≈ (πf/rate)²/3). The filter state starts as if
    the input had been constant at its first value forever (the installation was running in trim
    before the record began).

    Parameters
    ----------
    values : array_like
        Input samples on a uniform grid [any unit].
    zpk : tuple or None
        Analog zeros, poles [rad/s] and gain; None returns the input unchanged.
    rate_hz : float
        Sample rate of ``values`` [Hz].

    Returns
    -------
    numpy.ndarray
        Filtered samples [same unit].
    """
    values = np.asarray(values, dtype=float)
    if zpk is None:
        return values.copy()
    from scipy import signal

    zeros, poles, gain = zpk
    sos = signal.zpk2sos(*signal.bilinear_zpk(zeros, poles, gain, fs=rate_hz))
    state = signal.sosfilt_zi(sos) * values[0]
    filtered, _ = signal.sosfilt(sos, values, zi=state)
    return filtered


# --------------------------------------------------------------------------- random streams

_NOISE_STREAMS = ("vane_noise", "gyro_noise", "accel_noise", "vibration_phase")


def _seed_sequence(seed) -> np.random.SeedSequence:
    if isinstance(seed, np.random.SeedSequence):
        return seed
    if isinstance(seed, np.random.Generator):
        return np.random.SeedSequence([int(x) for x in seed.integers(0, 2**63 - 1, size=4)])
    if isinstance(seed, int | np.integer) and not isinstance(seed, bool) and seed >= 0:
        return np.random.SeedSequence(int(seed))
    raise ValueError(
        f"seed must be a non-negative int, numpy.random.SeedSequence or Generator, got {seed!r}"
    )


def _stream_generators(seed) -> dict[str, np.random.Generator]:
    # One child per noise source, keyed by position, so switching one source on or off never
    # changes another's realisation; built without spawn() so a passed SeedSequence is not mutated.
    root = _seed_sequence(seed)
    return {
        name: np.random.default_rng(
            np.random.SeedSequence(root.entropy, spawn_key=(*root.spawn_key, index))
        )
        for index, name in enumerate(_NOISE_STREAMS)
    }


def _noise_spectrum(rng, n_samples: int, rate_hz: float, asd: float, bandwidth_hz: float):
    # White (one-sided density asd²) from 0 to bandwidth_hz, nothing above, drawn in the
    # frequency domain: the rfft bins 1 … last (0 < f ≤ bandwidth_hz) of the fine-grid noise,
    # and last. Every bin of the grid is drawn and those above are dropped, as gustpipe 0.1.0
    # did before the exact chains: the same seed gives the same noise as then, so a study's
    # records are the same records (the unused draws cost ~25 ms per channel at 600 s)
    last = min(n_samples // 2, int(math.floor(bandwidth_hz * n_samples / rate_hz)) + 1)
    while last > 0 and last * rate_hz / n_samples > bandwidth_hz:
        last -= 1
    draws = rng.standard_normal((2, n_samples // 2 + 1))
    bins = (draws[0, 1 : last + 1] + 1j * draws[1, 1 : last + 1]) * (
        asd * np.sqrt(n_samples * rate_hz / 4.0)
    )
    return bins, last


def _band_limited_noise(rng, n_samples: int, rate_hz: float, asd: float, bandwidth_hz: float):
    if asd == 0.0:  # each source has its own stream: not drawing changes no other source
        return np.zeros(n_samples)
    bins, last = _noise_spectrum(rng, n_samples, rate_hz, asd, bandwidth_hz)
    spectrum = np.zeros(n_samples // 2 + 1, dtype=complex)
    spectrum[1 : last + 1] = bins
    return np.fft.irfft(spectrum, n_samples)


def _band_limited_values(bins, n_samples: int, start: int, step: int, count: int) -> np.ndarray:
    """``irfft(spectrum, n_samples)[start + step·j]`` for ``j < count``, where ``bins`` holds
    the spectrum's bins 1, 2, … (along the last axis; leading axes are separate spectra) and
    every other bin (DC, Nyquist, above) is zero.

    The fine grid's length is rarely a product of small primes, so its inverse FFT is slow;
    these few values are a chirp-z transform instead (Bluestein's convolution on a power-of-two
    FFT), with every phase reduced modulo the period in integers first so that none loses
    precision: the values agree with the inverse FFT to rounding (tests/test_throughput.py).
    """
    n, n_bins = int(n_samples), np.shape(bins)[-1]
    bin_index = np.arange(1, n_bins + 1, dtype=np.int64)
    out_index = np.arange(count, dtype=np.int64)
    if n_bins == 0 or count == 0:
        return np.zeros(np.shape(bins)[:-1] + (count,))

    def turns(numerator, denominator):  # exp(2πi·numerator/denominator), numerator reduced
        return np.exp(2j * np.pi * (numerator % denominator) / denominator)

    # Σ_u c_u w^{u·j} with k = u + 1, w = exp(2πi·step/n); u·j = (u² + j² − (j − u)²)/2
    c = bins * turns(bin_index * start, n)
    u = bin_index - 1
    lags = np.arange(-(n_bins - 1), count, dtype=np.int64)
    size = 1 << int(n_bins + count - 2).bit_length()
    folded = np.fft.ifft(
        np.fft.fft(c * turns(step * u * u, 2 * n), size)
        * np.fft.fft(np.conj(turns(step * lags * lags, 2 * n)), size)
    )[..., n_bins - 1 : n_bins - 1 + count]
    values = folded * turns(step * out_index * out_index, 2 * n) * turns(step * out_index, n)
    return (2.0 / n) * values.real


def _recorded_noise(
    rng, fine, asd: float, bandwidth_hz: float, lowpass, delay_s: float = 0.0
) -> np.ndarray:
    """One channel's :func:`_recorded_noises`."""
    return _recorded_noises([(rng, asd, delay_s)], fine, bandwidth_hz, lowpass)[0]


def _recorded_noises(sources, fine, bandwidth_hz: float, lowpass) -> np.ndarray:
    """The band-limited noise after the analog low-pass, at the recorder instants only: what
    adding :func:`_band_limited_noise` on the fine grid before the low-pass and sampling gives
    (the filter is linear), without the fine grid's noise. ``sources`` lists (generator,
    density [unit/√Hz], channel delay [s]) per channel; they share the grid, the low-pass and
    one batched transform. Returns (channels, instants).

    The low-pass's output is its periodic steady state (the spectrum times the discrete
    filter's response, evaluated at the instants) plus its start-up transient; over the first
    samples, until the slowest pole has decayed by 10⁻²⁰, the filter is run on the noise itself
    from the same initial state as :func:`analog_filter`. A channel delay τ is a phase shift of
    the periodic steady state (exact between fine samples); over the start-up the filtered fine
    samples are interpolated linearly, and beyond the fine grid's ends the end values are held,
    as the fine-grid path does.
    """
    from scipy import signal

    n_fine, rate_hz = fine.n_fine, fine.rate_hz
    drawn = [_noise_spectrum(rng, n_fine, rate_hz, asd, bandwidth_hz) for rng, asd, _ in sources]
    bins, last = np.array([d[0] for d in drawn]), drawn[0][1]
    count = len(fine.record_index)
    step = int(fine.record_index[1]) if count > 1 else 1  # fine samples per recorder sample
    k = np.arange(1, last + 1)
    if lowpass is not None:
        zeros, poles, gain = signal.bilinear_zpk(*lowpass, fs=rate_hz)
        sos = signal.zpk2sos(zeros, poles, gain)
        _, response = signal.sosfreqz(sos, worN=2.0 * np.pi * k / n_fine)
        filtered = bins * response
    else:
        filtered = bins
    delays_s = np.array([delay_s for _, _, delay_s in sources])
    shifted = filtered.copy()
    for i, delay_s in enumerate(delays_s):
        if delay_s != 0.0:
            shifted[i] *= np.exp(-2j * np.pi * k * ((delay_s * rate_hz) % n_fine) / n_fine)
    recorded = _band_limited_values(shifted, n_fine, 0, step, count)
    # fine-grid index each sample holds
    positions = fine.record_index[None, :] - delays_s[:, None] * rate_hz
    for i in np.flatnonzero(delays_s):
        for outside, index in ((positions[i] < 0.0, 0), (positions[i] > n_fine - 1, n_fine - 1)):
            if np.any(outside):
                recorded[i, outside] = _band_limited_values(filtered[i], n_fine, index, 1, 1)[0]
    if lowpass is None:
        return recorded
    slowest = float(np.max(np.abs(poles)))
    settle = n_fine if slowest >= 1.0 else int(math.ceil(math.log(1e-20) / math.log(slowest)))
    settle = min(n_fine, settle + 1)
    early = positions <= settle - 1
    if np.any(early):
        noise = _band_limited_values(bins, n_fine, 0, 1, settle)
        for i, delay_s in enumerate(delays_s):
            started = analog_filter(noise[i], lowpass, rate_hz)
            if delay_s == 0.0:
                recorded[i, early[i]] = started[fine.record_index[early[i]]]
            else:
                recorded[i, early[i]] = np.interp(positions[i, early[i]], np.arange(settle), started)
    return recorded


# --------------------------------------------------------------------------- exact chains


@dataclass(frozen=True)
class _LinearChain:
    """An analog chain (sensor × low-pass) in state space, built as a cascade of first- and
    second-order sections so that its matrices stay well scaled at any order.

    The discrete equivalents are exact for an input that is a cubic polynomial over each step:
    the state x and the input's basis σʲ/j! together obey a linear ODE whose matrix exponential
    (Van Loan's augmented-matrix method) gives x(σ) = Φ(σ)·x(0) + Γ(σ)·c, c the interval's
    polynomial coefficients.
    """

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: float
    zpks: tuple

    @classmethod
    def of(cls, *zpks) -> _LinearChain | None:
        """The series connection of analog (zeros, poles [rad/s], gain) systems; None when every
        one is None (a chain without dynamics)."""
        from scipy import signal

        zpks = tuple(z for z in zpks if z is not None)
        if not zpks:
            return None
        a, b, c, d = np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.ones((1, 1))
        for zeros, poles, gain in zpks:
            for section in _sections(zeros, poles, gain):
                a2, b2, c2, d2 = signal.zpk2ss(*section)
                n1, n2 = len(a), len(a2)
                a = np.block([[a, np.zeros((n1, n2))], [b2 @ c, a2]])
                b = np.vstack([b, b2 @ d])
                c = np.hstack([d2 @ c, c2])
                d = d2 @ d
        return cls(a, b[:, 0], c[0], float(d[0, 0]), zpks)

    def response(self, frequency_hz) -> tuple[np.ndarray, np.ndarray]:
        """H(s) and d²H/ds² of the whole chain at s = i·2πf [-, s²]."""
        s = 2j * np.pi * np.asarray(frequency_hz, dtype=float)
        response = np.ones(s.shape, dtype=complex)
        first = np.zeros(s.shape, dtype=complex)  # H'/H = Σ 1/(s − z) − Σ 1/(s − p)
        second = np.zeros(s.shape, dtype=complex)  # Σ −1/(s − z)² + Σ 1/(s − p)²
        for zpk in self.zpks:
            zeros, poles, _ = zpk
            response = response * analog_response(zpk, frequency_hz)
            for root, sign in [(z, 1.0) for z in zeros] + [(p, -1.0) for p in poles]:
                first += sign / (s - root)
                second -= sign / (s - root) ** 2
        return response, response * (first**2 + second)

    def steady_state(self, value) -> np.ndarray:
        """States for an input constant at ``value`` forever (DC steady state)."""
        return -np.linalg.solve(self.a, self.b) * value

    def propagators(self, step_s: float) -> tuple[np.ndarray, np.ndarray]:
        """Φ (n, n) and Γ (n, 4) over ``step_s`` for the input Σ cₘ σ^(3−m) (PPoly order)."""
        from scipy import linalg

        n = len(self.a)
        augmented = np.zeros((n + 4, n + 4))
        augmented[:n, :n] = self.a
        augmented[:n, n] = self.b
        augmented[n : n + 3, n + 1 : n + 4] = np.eye(3)  # v₀' = v₁, v₁' = v₂, v₂' = v₃
        exponential = linalg.expm(augmented * step_s)
        # the column of vⱼ answers the input σʲ/j!; PPoly coefficient m multiplies σ^(3−m)
        factorials = np.array([6.0, 2.0, 1.0, 1.0])
        forcing = exponential[:n, n : n + 4][:, ::-1] * factorials
        return np.ascontiguousarray(exponential[:n, :n]), np.ascontiguousarray(forcing)


def _sections(zeros, poles, gain):
    """An all-pole analog system as first/second-order (zeros, poles, gain) sections of unit DC
    gain, the overall gain on the first; a system with zeros stays whole."""
    zeros, poles = np.asarray(zeros), np.asarray(poles)
    if len(zeros) or not len(poles):
        return [(zeros, poles, gain)]
    upper = sorted((p for p in poles if p.imag > 0.0), key=lambda p: (p.real, p.imag))
    real = sorted(p.real for p in poles if p.imag == 0.0)
    groups = [np.array([p, np.conj(p)]) for p in upper] + [np.array([p]) for p in real]
    if sum(len(g) for g in groups) != len(poles):
        raise ValueError("poles must come in complex-conjugate pairs")
    dc_gains = [float(np.real(np.prod(-g))) for g in groups]
    overall = float(np.real(gain)) / float(np.prod(dc_gains))
    return [
        (np.array([]), group, dc * (overall if i == 0 else 1.0))
        for i, (group, dc) in enumerate(zip(groups, dc_gains, strict=True))
    ]


def _propagate(transition, forcing, x0, coefficients) -> np.ndarray:
    """States of x_{k+1} = Φ x_k + Γ c_k, k = 0 … K−1, as (K + 1, n).

    Blocked so that numpy does the work: within blocks of L steps the response from rest runs
    for all blocks at once, the block starts follow by Φ^L, and each block's free response is
    added with the powers Φ¹ … Φ^L (about 2L + K/L small matrix products instead of K). Every
    product is small: a multithreaded BLAS call on the whole record would cost more in thread
    hand-offs than it computes.
    """
    steps, n = len(coefficients), len(transition)
    block = max(1, int(math.sqrt(steps / 2.0)))
    n_blocks = -(-steps // block)
    padded = np.zeros((n_blocks * block, coefficients.shape[1]))
    padded[:steps] = coefficients
    # (step in block, block, coefficient): each step of the loop below is one contiguous slab
    padded = np.ascontiguousarray(padded.reshape(n_blocks, block, -1).transpose(1, 0, 2))
    forced = np.empty((block, n_blocks, n))
    state = np.zeros((n_blocks, n))
    powers = np.empty((block, n, n))
    power = np.eye(n)
    transition_t, forcing_t = np.ascontiguousarray(transition.T), np.ascontiguousarray(forcing.T)
    for i in range(block):
        state = state @ transition_t
        state += padded[i] @ forcing_t
        forced[i] = state
        power = transition @ power
        powers[i] = power
    starts = np.empty((n_blocks, n))
    start = np.asarray(x0, dtype=float)
    for j in range(n_blocks):
        starts[j] = start
        start = powers[-1] @ start + forced[-1, j]
    forced += np.matmul(starts[None], powers.transpose(0, 2, 1))
    states = np.empty((steps + 1, n))
    states[0] = x0
    states[1:] = forced.transpose(1, 0, 2).reshape(-1, n)[:steps]
    return states


def _locate(t_knots: np.ndarray, t_s: np.ndarray):
    """Interval index k and time σ since its start [s] of each instant (the last knot itself
    is interval N−1 at σ = 0)."""
    step_s = (t_knots[-1] - t_knots[0]) / (len(t_knots) - 1)
    k = np.floor((t_s - t_knots[0]) / step_s + 1e-9).astype(np.int64)
    k = np.clip(k, 0, len(t_knots) - 1)
    return k, t_s - t_knots[k]


def _horner(coefficients: np.ndarray, since_s: np.ndarray) -> np.ndarray:
    value = coefficients[..., 0]
    for m in range(1, coefficients.shape[-1]):
        value = value * since_s + coefficients[..., m]
    return value


def _chain_at(chain, t_knots, coefficients, t_s, initial_offset=None) -> np.ndarray:
    """Output of ``chain`` at the instants ``t_s`` for the piecewise-cubic input of
    ``coefficients`` (intervals, 4) on ``t_knots``, started in the steady state of the input's
    first value (plus ``initial_offset`` states): exact to rounding for that input.

    The states are propagated over the truth steps by Φ(h), Γ(h), h the mean step (one pair
    serves every step: exact for a uniform truth; one uniform only to the 1e-4 of a step that
    :func:`measure` accepts is off by that fraction of a step's change); each instant is then reached from its interval's start with
    Φ(σ), Γ(σ), one pair per distinct offset σ (one or two on a recorder rate dividing the truth
    rate).
    """
    # the last knot is an interval of its own with a constant (its value) and σ = 0
    last = np.zeros((1, 4))
    last[0, 3] = _horner(coefficients[-1], t_knots[-1] - t_knots[-2])
    padded = np.vstack([coefficients, last])
    k, since_s = _locate(t_knots, t_s)
    if chain is None:
        return _horner(padded[k], since_s)
    step_s = (t_knots[-1] - t_knots[0]) / (len(t_knots) - 1)
    transition, forcing = chain.propagators(step_s)
    x0 = chain.steady_state(coefficients[0, 3])
    if initial_offset is not None:
        x0 = x0 + initial_offset
    states = _propagate(transition, forcing, x0, coefficients)
    # offsets equal to 1e-9 of a step share their propagators (a time error of ~1e-11 s)
    fraction = np.round(since_s / step_s, 9)
    out = np.empty(len(t_s))
    for value in np.unique(fraction):
        at = fraction == value
        if value == 0.0:
            out[at] = np.einsum("kn,n->k", states[k[at]], chain.c)
            continue
        transition_s, forcing_s = chain.propagators(value * step_s)
        out[at] = np.einsum("kn,n->k", states[k[at]], chain.c @ transition_s) + np.einsum(
            "km,m->k", padded[k[at]], chain.c @ forcing_s
        )  # einsum: no multithreaded BLAS for a product this thin
    if chain.d != 0.0:
        out += chain.d * _horner(padded[k], since_s)
    return out


def _vibration_at(fine: _ExactTruth, spec: InstrumentSpec, chain, rng, t_s):
    """The engine vibration through ``chain`` at the instants ``t_s``, computed rather than
    simulated, and the chain's initial-state offset that carries its start-up transient.

    Each line A·sin(θ + φ), θ = 2π·r·∫f dt (f = rpm/60 linear between truth samples, as the
    fine-grid path interpolates it, so ∫f dt is exact) leaves a linear chain, to quasi-steady
    accuracy, as A·|H(r f)|·sin(θ + φ + ∠H(r f)) at the instantaneous frequency; the frequency's
    rate of change ω̇ adds the first correction, A·Im(e^{i(θ+φ)}·(i ω̇/2)·d²H/ds²) (θ(t − τ)
    expanded to second order under the impulse response). Sampling that at the recorder
    instants aliases what the low-pass let through. The fine-grid path starts its
    filters in the steady state of the first input value (the line's sin φ as if constant): the
    difference between that state and the sinusoid's steady state at t₀ is returned as an
    initial-state offset, whose free response is the start-up transient.
    """
    phases = rng.uniform(0.0, 2.0 * np.pi, size=2)  # drawn as the fine-grid path draws them
    if not _vibrates(spec):
        return np.zeros(len(t_s)), None
    t_knots = fine.t_truth
    shaft_hz = fine.rpm / 60.0
    cycles = np.cumsum(0.5 * (shaft_hz[1:] + shaft_hz[:-1]) * np.diff(t_knots))
    cycles = np.concatenate(([0.0], cycles))
    k, since_s = _locate(t_knots, t_s)
    nxt = np.minimum(k + 1, len(t_knots) - 1)
    width_s = np.where(nxt > k, t_knots[nxt] - t_knots[k], 1.0)
    slope = (shaft_hz[nxt] - shaft_hz[k]) / width_s
    frequency_hz = shaft_hz[k] + slope * since_s
    turned = cycles[k] + shaft_hz[k] * since_s + 0.5 * slope * since_s**2
    blade_ratio = spec.propeller_gear_ratio * spec.propeller_blade_count
    lines = (
        (spec.vibration_shaft_amplitude_mps2, 1.0, phases[0]),
        (spec.vibration_blade_amplitude_mps2, blade_ratio, phases[1]),
    )
    out = np.zeros(len(t_s))
    offset = None if chain is None else np.zeros(len(chain.a))
    slope_at_start = (shaft_hz[1] - shaft_hz[0]) / (t_knots[1] - t_knots[0])
    for amplitude, ratio, phase in lines:
        response = 1.0
        if chain is not None:
            response, curvature = chain.response(ratio * frequency_hz)
            response = response + 0.5j * (2.0 * np.pi * ratio * slope) * curvature
        out += amplitude * np.imag(response * np.exp(1j * (2.0 * np.pi * ratio * turned + phase)))
        if chain is not None:
            # the states' own response (sI − A)⁻¹B at t₀, with the same chirp correction
            # (iω̇/2)·d²/ds² (sI − A)⁻¹B = iω̇·(sI − A)⁻³B
            resolvent = 2j * np.pi * ratio * shaft_hz[0] * np.eye(len(chain.a)) - chain.a
            steady = np.linalg.solve(resolvent, chain.b)
            chirp = np.linalg.solve(resolvent, np.linalg.solve(resolvent, steady))
            steady = steady + 1j * (2.0 * np.pi * ratio * slope_at_start) * chirp
            offset += amplitude * (
                chain.steady_state(np.sin(phase)) - np.imag(steady * np.exp(1j * phase))
            )
    return out, offset


class _Channel(NamedTuple):
    """One tape channel of the exact path: its input's cubic coefficients, its sensor, and what
    follows the sensor (gain, bias, delay, A-D full scale, noise density and stream)."""

    name: str
    coefficients: np.ndarray
    sensor: tuple | None
    gain: float
    bias: float
    delay_s: float
    full_scale: float
    noise_asd: float
    stream: str


def _measure_exact(fine: _ExactTruth, spec: InstrumentSpec, seed, sample_rate_hz) -> pd.DataFrame:
    """The tape without a fine grid: every chain is linear after its input, so each runs as its
    exact discrete equivalent on the truth's own steps (:func:`_chain_at`), the vibration is
    computed (:func:`_vibration_at`) and the noise is evaluated at the recorder instants
    (:func:`_recorded_noise`). The pointwise nonlinear inputs (the boom-tip flow angle's
    arctan, the gravity tilt's cosines) are evaluated at the truth samples and splined like the
    other inputs."""
    if _is_static(spec):
        return _measure_fine(fine, spec, seed, sample_rate_hz)
    import pandas as pd

    rng = _stream_generators(seed)
    nyquist_hz = sample_rate_hz / 2.0
    lowpass = spec.lowpass_zpk()
    t_knots = fine.t_truth
    t_record = fine.t_truth[0] + fine.record_index / fine.rate_hz
    t_end = fine.t_truth[0] + (fine.n_fine - 1) / fine.rate_hz  # where the fine grid ends
    flow_angle, tilt, pitch_rate, accel_input = fine.inputs(spec.vane_arm_m)

    if spec.accel_senses_gravity:
        accel_input = accel_input + STANDARD_GRAVITY_MPS2 * tilt
        accel_input[:, 3] -= STANDARD_GRAVITY_MPS2 * tilt[0, 3]
    channels = (
        _Channel("alpha_vane_rad", (1.0 + spec.vane_upwash_factor) * flow_angle, spec.vane_zpk(),
                 1.0, 0.0, spec.alpha_delay_s, spec.alpha_full_scale_rad,
                 spec.vane_noise_asd_rad_rthz, "vane_noise"),
        _Channel("q_radps", pitch_rate, spec.gyro_zpk(),
                 1.0 + spec.gyro_scale_factor_error, spec.gyro_bias_radps, spec.q_delay_s,
                 spec.q_full_scale_radps, spec.gyro_noise_asd_radps_rthz, "gyro_noise"),
        _Channel("accel_up_mps2", accel_input, spec.accel_zpk(),
                 1.0 + spec.accel_scale_factor_error, spec.accel_bias_mps2, spec.accel_delay_s,
                 spec.accel_full_scale_mps2, spec.accel_noise_asd_mps2_rthz, "accel_noise"),
    )  # fmt: skip
    noisy = [(rng[c.stream], c.noise_asd, c.delay_s) for c in channels if c.noise_asd != 0.0]
    noises = iter(_recorded_noises(noisy, fine, nyquist_hz, lowpass) if noisy else ())
    recorded = {}
    for channel in channels:
        chain = _LinearChain.of(channel.sensor, lowpass)
        # the sample stamped t holds the signal at t − τ; before and after the record the
        # installation holds its first and last values, as the fine-grid path does
        t_s = np.clip(t_record - channel.delay_s, t_knots[0], t_end)
        offset = None
        signal_at = 0.0
        if channel.name == "accel_up_mps2":
            signal_at, offset = _vibration_at(fine, spec, chain, rng["vibration_phase"], t_s)
        signal_at = signal_at + _chain_at(chain, t_knots, channel.coefficients, t_s, offset)
        sampled = channel.gain * signal_at + channel.bias
        if channel.noise_asd != 0.0:
            sampled = sampled + next(noises)
        recorded[channel.name] = _quantise(sampled, spec.quantisation_bits, channel.full_scale)
    return pd.DataFrame({"t_s": fine.t_truth[0] + np.arange(len(t_record)) / sample_rate_hz,
                         **recorded})  # fmt: skip


def _measure_prepared(fine, spec: InstrumentSpec, seed, sample_rate_hz) -> pd.DataFrame:
    """:func:`measure` on a truth already prepared by :func:`_prepare_truth` (its path)."""
    if isinstance(fine, _ExactTruth):
        return _measure_exact(fine, spec, seed, sample_rate_hz)
    return _measure_fine(fine, spec, seed, sample_rate_hz)


# --------------------------------------------------------------------------- the measurement


@dataclass(frozen=True)
class _FineTruth:
    """The truth's cubic spline and the fine grid; columns evaluated when a chain asks for them.

    ``columns('fine')`` holds every fine instant (what a chain with dynamics, noise or a delay
    simulates), ``columns('record')`` only the recorder instants (a static chain reads the truth
    there, and evaluating the spline point by point gives the very same values). Each grid is
    evaluated once and kept, so the error budget's many measurements share it.
    """

    t_s: np.ndarray
    rate_hz: float
    record_index: np.ndarray
    spline: object
    names: tuple
    t_truth: np.ndarray
    rpm: np.ndarray
    evaluated: dict = dataclasses.field(default_factory=dict, compare=False, repr=False)

    @property
    def n_fine(self) -> int:
        return len(self.t_s)

    def columns(self, grid: str) -> dict:
        if grid not in self.evaluated:
            t_s = self.t_s if grid == "fine" else self.t_s[self.record_index]
            self.evaluated[grid] = _spline_columns(self, t_s)
        return self.evaluated[grid]


def _spline_columns(truth, t_s: np.ndarray) -> dict:
    values = truth.spline(t_s)
    columns = {name: values[:, j] for j, name in enumerate(truth.names)}
    columns["engine_rpm"] = np.interp(t_s, truth.t_truth, truth.rpm)
    return columns


@dataclass(frozen=True)
class _ExactTruth:
    """The truth samples for the exact discrete chains (:func:`_measure_exact`).

    The fine grid is only a number here: ``n_fine`` samples at ``rate_hz`` are the period on
    which the noise is drawn, so that this path's noise is the fine-grid path's at that rate, and
    ``record_index`` names the recorder instants on it (t₀ + index / rate). :meth:`inputs` splines
    the chains' inputs (one spline per vane arm, kept, so the error budget's measurements share
    it); ``columns('record')`` is what a static chain reads: the truth samples where the recorder
    instants are truth instants, else the truth's spline as :class:`_FineTruth` reads it.
    """

    n_fine: int
    rate_hz: float
    record_index: np.ndarray
    names: tuple
    t_truth: np.ndarray
    rpm: np.ndarray
    samples: np.ndarray
    evaluated: dict = dataclasses.field(default_factory=dict, compare=False, repr=False)

    @property
    def spline(self):
        if "spline" not in self.evaluated:
            from scipy import interpolate

            self.evaluated["spline"] = interpolate.CubicSpline(self.t_truth, self.samples, axis=0)
        return self.evaluated["spline"]

    def columns(self, grid: str) -> dict:
        if grid != "record":
            raise ValueError("the exact path evaluates the truth at the recorder instants only")
        if grid not in self.evaluated:
            t_s = self.t_truth[0] + self.record_index / self.rate_hz
            step_s = (self.t_truth[-1] - self.t_truth[0]) / (len(self.t_truth) - 1)
            on_knot = np.rint((t_s - self.t_truth[0]) / step_s).astype(np.int64)
            inside = on_knot.size and 0 <= on_knot[0] and on_knot[-1] < len(self.t_truth)
            if inside and np.max(np.abs(self.t_truth[on_knot] - t_s)) <= 1e-9 * step_s:
                # every instant is a truth sample (a 200 Hz flight read at 100 Hz): the spline
                # passes through its knots, so these are its values there without building it
                # (they differ by the rounding of t − knot, ~1e-16 s times the slope)
                columns = {name: self.samples[on_knot, j] for j, name in enumerate(self.names)}
                columns["engine_rpm"] = self.rpm[on_knot]
                self.evaluated[grid] = columns
            else:
                self.evaluated[grid] = _spline_columns(self, t_s)
        return self.evaluated[grid]

    def inputs(self, arm_m: float) -> np.ndarray:
        """Cubic coefficients (4, intervals, 4) of the boom-tip flow angle, the gravity tilt
        cos θ cos φ, q and the acceleration increment, per truth interval, highest power first
        (scipy's PPoly layout, in time since the interval's start [s]). The nonlinear two are
        evaluated at the truth samples and splined like the others (not-a-knot)."""
        key = ("inputs", float(arm_m))
        if key not in self.evaluated:
            from scipy import interpolate

            knots = {name: self.samples[:, j] for j, name in enumerate(self.names)}
            tilt = np.cos(knots["theta_true_rad"]) * np.cos(knots["phi_rad"])
            stacked = np.column_stack([
                vane_flow_angle_rad(knots, arm_m), tilt, knots["q_true_radps"],
                knots["accel_up_true_mps2"],
            ])  # fmt: skip
            spline = interpolate.CubicSpline(self.t_truth, stacked, axis=0)
            self.evaluated[key] = np.ascontiguousarray(np.transpose(spline.c, (2, 1, 0)))
        return self.evaluated[key]


def _truth_rate_hz(t_s: np.ndarray, name: str) -> float:
    if t_s.ndim != 1 or len(t_s) < 4:
        raise ValueError(f"{name} must hold at least 4 samples")
    steps = np.diff(t_s)
    if not np.all(np.isfinite(t_s)) or np.any(steps <= 0.0):
        raise ValueError(f"{name} must be finite and strictly increasing")
    step = (t_s[-1] - t_s[0]) / (len(t_s) - 1)
    if np.max(np.abs(steps - step)) > 1e-4 * step:
        raise ValueError(f"{name} must be uniformly sampled")
    return 1.0 / step


def _default_internal_rate_hz(sample_rate_hz: float, max_line_hz: float) -> float:
    wanted = max(MIN_INTERNAL_RATE_HZ, 20.0 * max_line_hz)
    return sample_rate_hz * math.ceil(wanted / sample_rate_hz - 1e-9)


#: How :func:`measure` computes the analog chains: exact discrete equivalents at the truth
#: instants (the default), or the bilinear simulation on the fine grid (the reference).
ANALOG_PATHS = ("exact", "fine_grid")


def _prepare_truth(truth, sample_rate_hz, spec, internal_rate_hz, analog="exact"):
    """The checked truth, its spline and the (fine or numeric) grid of one measurement path."""
    import pandas as pd
    from scipy import interpolate

    if analog not in ANALOG_PATHS:
        raise ValueError(f"analog must be one of {list(ANALOG_PATHS)}, got {analog!r}")
    if not isinstance(truth, pd.DataFrame):
        raise ValueError("truth must be a pandas DataFrame")
    missing = [c for c in TRUTH_COLUMNS if c not in truth.columns]
    if missing:
        raise ValueError(f"truth lacks column(s) {missing}")
    if not (isinstance(sample_rate_hz, int | float) and 0.0 < sample_rate_hz <= 1.0e5):
        raise ValueError(f"sample_rate_hz must be in (0, 1e5], got {sample_rate_hz!r}")
    t_truth = truth["t_s"].to_numpy(dtype=float)
    truth_rate = _truth_rate_hz(t_truth, "truth['t_s']")
    if truth_rate < sample_rate_hz * (1.0 - 1e-9):
        raise ValueError(
            f"truth rate {truth_rate:g} Hz must be >= sample_rate_hz ({sample_rate_hz:g} Hz)"
        )
    rpm = truth["engine_rpm"].to_numpy(dtype=float)
    max_line_hz = max(spec.vibration_frequencies_hz(float(np.max(rpm))))
    if internal_rate_hz is None:
        internal_rate_hz = _default_internal_rate_hz(sample_rate_hz, max_line_hz)
    ratio = internal_rate_hz / sample_rate_hz
    if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
        raise ValueError(
            f"internal_rate_hz must be an integer multiple of sample_rate_hz, got {internal_rate_hz}"
        )
    fastest_hz = max(max_line_hz, spec.lowpass_corner_hz or 0.0, sample_rate_hz / 2.0)
    if internal_rate_hz < 4.0 * fastest_hz:
        raise ValueError(
            f"internal_rate_hz must be >= {4.0 * fastest_hz:g} Hz (4 × the fastest modelled "
            f"frequency), got {internal_rate_hz}"
        )
    duration_s = t_truth[-1] - t_truth[0]
    n_fine = int(math.floor(duration_s * internal_rate_hz + 1e-6)) + 1
    n_record = int(math.floor(duration_s * sample_rate_hz + 1e-6)) + 1
    record_index = np.arange(n_record) * int(round(ratio))
    names = [c for c in TRUTH_COLUMNS if c not in ("t_s", "engine_rpm")]
    stacked = np.column_stack([truth[c].to_numpy(dtype=float) for c in names])
    if not np.all(np.isfinite(stacked)) or not np.all(np.isfinite(rpm)):
        raise ValueError("truth holds non-finite values")
    if analog == "exact":
        return _ExactTruth(
            n_fine, float(internal_rate_hz), record_index, tuple(names), t_truth, rpm, stacked
        )
    spline = interpolate.CubicSpline(t_truth, stacked, axis=0)
    t_fine = t_truth[0] + np.arange(n_fine) / internal_rate_hz
    return _FineTruth(
        t_fine, float(internal_rate_hz), record_index, spline, tuple(names), t_truth, rpm
    )


#: Truth columns :func:`vane_flow_angle_rad` reads.
VANE_FLOW_COLUMNS = (
    "u_body_mps", "w_body_mps", "q_true_radps", "theta_true_rad", "phi_rad", "w_gust_vane_true_mps"
)


def vane_flow_angle_rad(columns, arm_m: float) -> np.ndarray:
    """True flow angle at the boom tip, before upwash and vane dynamics [rad].

    Parameters
    ----------
    columns : mapping or pandas.DataFrame
        Truth with the columns of :data:`VANE_FLOW_COLUMNS` (SI).
    arm_m : float
        Boom-tip distance ahead of the CG [m].
    """
    theta, phi = columns["theta_true_rad"], columns["phi_rad"]
    gust = columns["w_gust_vane_true_mps"]
    # air velocity relative to the boom tip, body axes: CG velocity + ω × (l, 0, 0) − gust
    u_rel = columns["u_body_mps"] - gust * np.sin(theta)
    w_rel = (
        columns["w_body_mps"] - columns["q_true_radps"] * arm_m + gust * np.cos(phi) * np.cos(theta)
    )
    return np.arctan2(w_rel, u_rel)


def _vibrates(spec: InstrumentSpec) -> bool:
    return spec.vibration_shaft_amplitude_mps2 != 0.0 or spec.vibration_blade_amplitude_mps2 != 0.0


def _vibration_mps2(columns: dict, rate_hz: float, spec: InstrumentSpec, rng) -> np.ndarray:
    phases = rng.uniform(0.0, 2.0 * np.pi, size=2)
    if not _vibrates(spec):
        return np.zeros_like(columns["engine_rpm"])
    shaft_hz = columns["engine_rpm"] / 60.0
    # the phase follows the engine speed history (∫ f dt), so rpm changes sweep the lines
    shaft_cycles = np.concatenate(
        ([0.0], np.cumsum(0.5 * (shaft_hz[1:] + shaft_hz[:-1])) / rate_hz)
    )
    blade_ratio = spec.propeller_gear_ratio * spec.propeller_blade_count
    return spec.vibration_shaft_amplitude_mps2 * np.sin(
        2.0 * np.pi * shaft_cycles + phases[0]
    ) + spec.vibration_blade_amplitude_mps2 * np.sin(
        2.0 * np.pi * blade_ratio * shaft_cycles + phases[1]
    )


def _is_static(spec: InstrumentSpec) -> bool:
    """No dynamics, noise, vibration or delay in any channel: the tape is the truth at the
    recorder instants, through static gains and the quantiser."""
    return (
        spec.vane_natural_frequency_hz is None
        and spec.gyro_natural_frequency_hz is None
        and spec.accel_natural_frequency_hz is None
        and spec.lowpass_corner_hz is None
        and spec.vane_noise_asd_rad_rthz == 0.0
        and spec.gyro_noise_asd_radps_rthz == 0.0
        and spec.accel_noise_asd_mps2_rthz == 0.0
        and not _vibrates(spec)
        and spec.alpha_delay_s == spec.q_delay_s == spec.accel_delay_s == 0.0
    )


def _record(fine: _FineTruth, values: np.ndarray, delay_s: float) -> np.ndarray:
    if len(values) == len(fine.record_index):  # a static chain, read at the instants already
        return values
    if delay_s == 0.0:
        return values[fine.record_index]
    # the analog signal is smooth on the fine grid (low-passed), so linear interpolation suffices
    return np.interp(fine.t_s[fine.record_index] - delay_s, fine.t_s, values)


def _quantise(values: np.ndarray, bits: int | None, full_scale: float) -> np.ndarray:
    if bits is None:
        return values
    step = 2.0 * full_scale / 2**bits
    # mid-tread quantiser, saturating at the converter's end codes
    codes = np.clip(np.round(values / step), -(2 ** (bits - 1)), 2 ** (bits - 1) - 1)
    return codes * step


def _measure_fine(fine: _FineTruth, spec: InstrumentSpec, seed, sample_rate_hz) -> pd.DataFrame:
    rng = _stream_generators(seed)
    columns = fine.columns("record" if _is_static(spec) else "fine")
    n_fine, rate = len(columns["engine_rpm"]), fine.rate_hz
    nyquist_hz = sample_rate_hz / 2.0
    lowpass = spec.lowpass_zpk()

    vane = (1.0 + spec.vane_upwash_factor) * vane_flow_angle_rad(columns, spec.vane_arm_m)
    vane = analog_filter(vane, spec.vane_zpk(), rate)

    gyro = analog_filter(columns["q_true_radps"], spec.gyro_zpk(), rate)
    gyro = (1.0 + spec.gyro_scale_factor_error) * gyro + spec.gyro_bias_radps

    accel = columns["accel_up_true_mps2"].copy()
    if spec.accel_senses_gravity:
        tilt = np.cos(columns["theta_true_rad"]) * np.cos(columns["phi_rad"])
        accel += STANDARD_GRAVITY_MPS2 * (tilt - tilt[0])
    accel += _vibration_mps2(columns, rate, spec, rng["vibration_phase"])
    accel = analog_filter(accel, spec.accel_zpk(), rate)
    accel = (1.0 + spec.accel_scale_factor_error) * accel + spec.accel_bias_mps2

    recorded = {}
    for name, values, delay_s, full_scale, noise_asd, stream in (
        ("alpha_vane_rad", vane, spec.alpha_delay_s, spec.alpha_full_scale_rad,
         spec.vane_noise_asd_rad_rthz, "vane_noise"),
        ("q_radps", gyro, spec.q_delay_s, spec.q_full_scale_radps,
         spec.gyro_noise_asd_radps_rthz, "gyro_noise"),
        ("accel_up_mps2", accel, spec.accel_delay_s, spec.accel_full_scale_mps2,
         spec.accel_noise_asd_mps2_rthz, "accel_noise"),
    ):  # fmt: skip
        # the noise enters just before the (linear) low-pass: without a delay to interpolate,
        # it is filtered and sampled on its own at the recorder instants
        apart = noise_asd != 0.0 and delay_s == 0.0
        if not apart:
            values = values + _band_limited_noise(rng[stream], n_fine, rate, noise_asd, nyquist_hz)
        sampled = _record(fine, analog_filter(values, lowpass, rate), delay_s)
        if apart:
            sampled = sampled + _recorded_noise(rng[stream], fine, noise_asd, nyquist_hz, lowpass)
        recorded[name] = _quantise(sampled, spec.quantisation_bits, full_scale)
    import pandas as pd

    t_record = fine.t_truth[0] + np.arange(len(fine.record_index)) / sample_rate_hz
    return pd.DataFrame({"t_s": t_record, **recorded})


def measure(
    truth: pd.DataFrame,
    spec: InstrumentSpec,
    sample_rate_hz: float,
    seed,
    *,
    internal_rate_hz: float | None = None,
    analog: Literal["exact", "fine_grid"] = "exact",
) -> pd.DataFrame:
    """Record the TR-89 tape channels from the flight stage's truth.

    Parameters
    ----------
    truth : pandas.DataFrame
        Flight-stage truth, one row per step at a uniform rate ≥ ``sample_rate_hz``, with at least
        the columns of :data:`TRUTH_COLUMNS` (SI; see ``docs/instruments.md``).
    spec : InstrumentSpec
        Instrumentation, e.g. ``preset('tr89')`` or ``InstrumentsConfig(...).resolve()``.
    sample_rate_hz : float
        Recorder (A-D) rate [Hz].
    seed : int or numpy.random.SeedSequence or numpy.random.Generator
        Source of the noise and vibration phases; the same seed gives bit-identical output, and
        each noise source has its own stream (switching one on or off leaves the others' draws
        unchanged).
    internal_rate_hz : float or None
        Rate of the fine grid, an integer multiple of ``sample_rate_hz``; None picks the
        smallest multiple ≥ max(4 kHz, 20 × the blade-passing frequency). ``analog='fine_grid'``
        simulates the analog chains on it; both paths draw the noise on its period, so the two
        record the same noise [Hz].
    analog : {'exact', 'fine_grid'}
        'exact' (default): every linear chain as its exact discrete equivalent on the truth's
        own steps, the vibration computed, the noise at the recorder instants (see
        ``docs/instruments.md``). 'fine_grid': the independent reference, the analog chains
        simulated on the fine grid by the bilinear transform [-].

    Returns
    -------
    pandas.DataFrame
        Columns :data:`MEASURED_COLUMNS`: ``t_s`` = t₀ + k/``sample_rate_hz`` (t₀ the first truth
        time) [s], ``alpha_vane_rad`` (vane angle to the body axis, trim α included) [rad],
        ``q_radps`` [rad/s], ``accel_up_mps2`` (increment from trim, positive up) [m/s²].
    """
    if not isinstance(spec, InstrumentSpec):
        raise ValueError("spec must be an InstrumentSpec (see preset() and InstrumentsConfig)")
    prepared = _prepare_truth(truth, sample_rate_hz, spec, internal_rate_hz, analog)
    return _measure_prepared(prepared, spec, seed, sample_rate_hz)
