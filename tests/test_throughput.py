"""What makes a run cheaper must not change what it computes (issue 18).

The instruments read a static chain at the recorder instants only, the error budget reuses the
run's tape and measures each spec once: every result here must be bit-identical to the full
computation it replaces. (The exact discrete chains, which change numbers by the fine grid's own
discretisation error, are compared with it in tests/test_instruments_exact.py.)
"""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
import yaml
from _synthetic_truth import synthetic_truth

from pipeline import cli, instruments
from pipeline.data import default_scenario
from pipeline.instruments import IDEAL, TR89, measure
from pipeline.reconstruct import error_budget

FS_HZ = 100.0
TAS_MPS = 75.0


@pytest.fixture(scope="module")
def truth() -> pd.DataFrame:
    return synthetic_truth(duration_s=20.0, sigma_w_mps=1.0, seed=18)


# static chains: upwash, gains, biases, gravity and the quantiser, nothing with memory
STATIC_SPECS = {
    "ideal": IDEAL,
    "gains_and_quantiser": IDEAL.with_effects(
        on=[
            "upwash",
            "gyro_bias",
            "gyro_scale",
            "accel_bias",
            "accel_scale",
            "accel_gravity",
            "quantisation",
        ]
    ),
}


@pytest.mark.parametrize("name", sorted(STATIC_SPECS))
def test_a_static_chain_read_at_the_instants_equals_the_fine_grid(truth, name, monkeypatch):
    spec = STATIC_SPECS[name]
    assert instruments._is_static(spec)
    quick = measure(truth, spec, FS_HZ, seed=3)
    assert quick.equals(measure(truth, spec, FS_HZ, seed=3, analog="fine_grid"))
    monkeypatch.setattr(instruments, "_is_static", lambda spec: False)
    # the fine-grid simulation, and the exact chains (here without dynamics: the splined
    # inputs read at the instants, which are truth samples)
    for analog in instruments.ANALOG_PATHS:
        full = measure(truth, spec, FS_HZ, seed=3, analog=analog)
        pd.testing.assert_frame_equal(quick, full, check_exact=True)


def test_a_static_chain_between_the_truth_instants_reads_the_spline():
    # a 150 Hz truth read at 100 Hz: every other instant falls between truth samples, so the
    # static read must evaluate the truth's spline there, as the fine-grid path does
    between = synthetic_truth(duration_s=6.0, rate_hz=150.0, sigma_w_mps=1.0, seed=5)
    quick = measure(between, IDEAL, FS_HZ, seed=3)
    assert quick.equals(measure(between, IDEAL, FS_HZ, seed=3, analog="fine_grid"))
    samples = between["q_true_radps"].to_numpy()[::3]  # the instants that are truth samples
    assert np.array_equal(quick["q_radps"].to_numpy()[::2], samples)
    assert not np.isin(quick["q_radps"].to_numpy()[1::2], between["q_true_radps"]).any()


@pytest.mark.parametrize(
    "spec",
    [TR89, IDEAL.with_effects(on=["vane_dynamics"]), dataclasses.replace(IDEAL, q_delay_s=0.004)],
    ids=["tr89", "vane_dynamics", "delay"],
)
def test_a_chain_with_memory_is_not_static(spec):
    assert not instruments._is_static(spec)


def _budget_arrays(budget):
    return {
        field.name: getattr(budget, field.name)
        for field in dataclasses.fields(budget)
        if isinstance(getattr(budget, field.name), np.ndarray)
    }


@pytest.mark.parametrize("effects", [False, True], ids=["budget", "with_effects"])
def test_error_budget_reusing_the_runs_tape_is_bit_identical(truth, effects):
    seed = np.random.SeedSequence(18, spawn_key=(1,))
    spec = TR89.with_effects(off=["vibration"]) if effects else TR89  # fewer effects: faster
    kwargs = dict(effects=effects, evaluate_from_s=2.0, correction="none")
    fresh = error_budget(truth, spec, FS_HZ, seed, TAS_MPS, **kwargs)
    tape = measure(truth, spec, FS_HZ, seed)
    reused = error_budget(truth, spec, FS_HZ, seed, TAS_MPS, measured=tape, **kwargs)
    assert reused.to_dict() == fresh.to_dict()
    for name, values in _budget_arrays(fresh).items():
        np.testing.assert_array_equal(_budget_arrays(reused)[name], values, err_msg=name)


def test_error_budget_rejects_a_tape_of_other_instants(truth):
    tape = measure(truth, TR89, FS_HZ, 0)
    with pytest.raises(ValueError, match="recorder instants"):
        error_budget(truth, TR89, FS_HZ, 0, TAS_MPS, effects=False, measured=tape.iloc[10:])
    with pytest.raises(ValueError, match="columns"):
        error_budget(truth, TR89, FS_HZ, 0, TAS_MPS, effects=False, measured=tape[["t_s"]])


# -- the recorded noise without the fine grid's noise ----------------------------------------


def _fine_grid(n_fine: int, ratio: int, rate_hz: float = 4000.0):
    t_s = np.arange(n_fine) / rate_hz
    record_index = np.arange((n_fine - 1) // ratio + 1) * ratio
    return instruments._FineTruth(t_s, rate_hz, record_index, None, (), t_s, t_s)


@pytest.mark.parametrize(
    "n_fine, lowpass",
    [
        (80_001, TR89.lowpass_zpk()),  # 20 s at 4 kHz: odd length, TR-89's Butterworth
        (80_000, dataclasses.replace(TR89, lowpass_kind="bessel", lowpass_order=6).lowpass_zpk()),
        # a 2 Hz corner: the start-up runs over 38 000 fine samples, then the steady state
        (80_001, dataclasses.replace(TR89, lowpass_corner_hz=2.0).lowpass_zpk()),
        (40_001, None),
    ],
    ids=["butterworth", "bessel_even_length", "slow_lowpass", "no_lowpass"],
)
def test_recorded_noise_equals_the_fine_grid_noise_through_the_lowpass(n_fine, lowpass):
    fine = _fine_grid(n_fine, ratio=40)
    asd, bandwidth_hz = 2.0e-3, 50.0
    draws = np.random.SeedSequence(5)
    # the reference: the whole fine grid's noise (inverse FFT), filtered, sampled
    noise = instruments._band_limited_noise(np.random.default_rng(draws), n_fine, 4000.0, asd,
                                            bandwidth_hz)  # fmt: skip
    reference = instruments.analog_filter(noise, lowpass, 4000.0)[fine.record_index]
    recorded = instruments._recorded_noise(
        np.random.default_rng(draws), fine, asd, bandwidth_hz, lowpass
    )
    # rounding only: the chirp-z values match the inverse FFT to ~1e-15 of the rms; a filter with
    # poles near 1 (2 Hz at 4 kHz: 1 - |p| = 1e-3) amplifies the reference's own rounding to
    # ~2e-11 of the rms (a wrong bin, phase or start-up would be of the order of the rms)
    np.testing.assert_allclose(recorded, reference, rtol=0.0, atol=1e-10 * np.std(reference))


def test_band_limited_values_at_any_progression_match_the_inverse_fft():
    n = 10_007  # prime
    bins, last = instruments._noise_spectrum(np.random.default_rng(2), n, 4000.0, 1.0, 300.0)
    assert last == 750  # 300 Hz × 10 007 / 4000 Hz = 750.5: bins 1 … 750
    spectrum = np.zeros(n // 2 + 1, dtype=complex)
    spectrum[1 : last + 1] = bins
    full = np.fft.irfft(spectrum, n)
    values = instruments._band_limited_values(bins, n, 123, 7, 1200)
    np.testing.assert_allclose(values, full[123 + 7 * np.arange(1200)], atol=1e-13 * np.std(full))


@pytest.mark.parametrize("analog", instruments.ANALOG_PATHS)
def test_measure_with_the_noise_apart_equals_the_fine_grid_path(truth, analog):
    # on the fine-grid path a delay of 1e-12 s sends every channel through the fine-grid noise
    # (the old algorithm); on the exact path it is the noise's phase shift. It moves the signal
    # by ~1e-10 of its rms, far below the noise (~1e-3 of it)
    spec = dataclasses.replace(TR89, quantisation_bits=None)
    apart = measure(truth, spec, FS_HZ, seed=4, analog=analog)
    delays = dict(alpha_delay_s=1e-12, q_delay_s=1e-12, accel_delay_s=1e-12)
    fine_grid = measure(
        truth, dataclasses.replace(spec, **delays), FS_HZ, seed=4, analog=analog
    )
    without_noise = measure(
        truth, spec.with_effects(off=["vane_noise", "gyro_noise", "accel_noise"]), FS_HZ, seed=4,
        analog=analog,
    )  # fmt: skip
    for column in ("alpha_vane_rad", "q_radps", "accel_up_mps2"):
        noise_rms = np.std(apart[column] - without_noise[column])
        assert noise_rms > 0.0
        np.testing.assert_allclose(apart[column], fine_grid[column], rtol=0.0,
                                   atol=1e-6 * noise_rms)  # fmt: skip


def test_deadband_study_fits_only_what_it_reports_and_the_same_numbers():
    from pipeline.analysis import counting

    record = np.random.default_rng(7).standard_normal(6000)
    study = counting.deadband_study(record, 0.01, 0.5, n_levels=11)
    sigma = float(np.std(record))
    for index, ratio in enumerate(study.deadband_over_sigma):
        full = counting.count(record, 0.01, 0.5, n_levels=11, deadband=ratio * sigma).sigma()
        assert study.sigma_c[index] == full["level_crossing"]
        assert study.sigma_p[index] == full["maxima"]
    assert study.sigma_c_s == study.sigma_c[0] and study.sigma_p_s == study.sigma_p[0]


# -- every second accounted for ---------------------------------------------------------------


def test_process_start_is_read_from_the_operating_system():
    probe = (
        "import time\n"
        "from pipeline.results import process_started_s\n"
        "time.sleep(0.5)\n"
        "print(time.perf_counter() - process_started_s())\n"
    )
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    age_s = float(done.stdout)
    # slept 0.5 s after an interpreter start and a small import; /proc counts in 10 ms ticks
    assert 0.49 <= age_s < 0.5 + 5.0


def test_summary_wall_times_add_up_to_the_total(tmp_path):
    data = yaml.safe_load(default_scenario().read_text())
    data["duration_s"] = 5.0
    data["outputs"] = {"figures": False, "recording": False}
    path = tmp_path / "short.yaml"
    path.write_text(yaml.safe_dump(data))
    assert cli.main(["run", str(path), "--out", str(tmp_path / "run")]) == 0
    times = json.loads((tmp_path / "run" / "summary.json").read_text())["wall_time_s"]
    stages = ("startup", "atmosphere", "trim", "flight", "instruments", "analysis", "reference",
              "error_budget", "write_tables")  # fmt: skip
    assert set(stages) <= set(times) and "figures" not in times and "recording" not in times
    assert all(times[name] >= 0.0 for name in stages)
    # startup holds this test process's whole life so far; the run after it must be covered too
    # (what is left is the CLI around the run: folder checks, summary writing)
    after_startup_s = times["total"] - times["startup"]
    covered_s = sum(v for name, v in times.items() if name not in ("total", "startup"))
    assert 0.9 * after_startup_s <= covered_s <= after_startup_s


# -- workers pay start-up once ----------------------------------------------------------------


def _loaded(name: str) -> bool:
    return name in sys.modules


def test_worker_pool_loads_the_preload_before_the_workers_start():
    from pipeline.interrupts import run_in_worker, worker_pool

    name = "colorsys"  # a module nothing here imports
    sys.modules.pop(name, None)
    pool = worker_pool(1, preload=(name,))
    try:
        assert _loaded(name)  # in this process, so that forked workers inherit it
        assert pool.submit(run_in_worker, _loaded, name).result(timeout=60)
    finally:
        pool.shutdown()


_CASE_PROBE = """
import importlib, json, sys, tempfile, yaml
from pathlib import Path
from pipeline.experiments.gust import RUN_MODULES
for name in RUN_MODULES:
    importlib.import_module(name)
before = set(sys.modules)
from pipeline.data import default_scenario
from pipeline.experiments.gust import run_scenario
from pipeline.outputs.runfolder import write_run_folder
from pipeline.scenario import parse_scenario
data = yaml.safe_load(default_scenario().read_text())
data.update(duration_s=3.0, outputs={"figures": False, "recording": False})
with tempfile.TemporaryDirectory() as scratch:
    write_run_folder(run_scenario(parse_scenario(data)), Path(scratch) / "run")
print(json.dumps(sorted(set(sys.modules) - before)))
"""


def test_a_case_after_the_preload_imports_no_library():
    done = subprocess.run(
        [sys.executable, "-c", _CASE_PROBE], capture_output=True, text=True, check=True
    )
    late = json.loads(done.stdout.strip().splitlines()[-1])
    libraries = {"scipy", "numpy", "pandas", "pyarrow", "jsbsim", "matplotlib", "pydantic"}
    assert not [name for name in late if name.split(".")[0] in libraries]


def test_error_budget_coherence_from_its_own_spectra_is_scipys_bit_for_bit():
    from scipy import signal

    from pipeline.reconstruct import _split

    rng = np.random.default_rng(4)
    ref = rng.standard_normal(5000)
    estimate = 0.8 * ref + 0.3 * rng.standard_normal(5000)
    *_, coherence = _split(estimate, ref, 100.0, 512)
    _, expected = signal.coherence(ref, estimate, fs=100.0, nperseg=512)
    assert np.array_equal(coherence, expected)
    # calm air: undefined, not a number
    *_, calm = _split(np.zeros(5000), np.zeros(5000), 100.0, 512)
    assert np.all(np.isnan(calm))


def test_the_same_seed_gives_the_noise_it_gave_before_the_exact_chains():
    # pinned from the fine-grid implementation this replaced (main at 6b80d36, same call): a
    # change of the draws would change every seeded study's records, not only their statistics
    truth = synthetic_truth(duration_s=20.0, sigma_w_mps=1.0, seed=18)
    spec = IDEAL.with_effects(on=["gyro_noise"], source=TR89)
    noise = measure(truth, spec, FS_HZ, seed=3)["q_radps"].to_numpy()
    noise = noise - truth["q_true_radps"].to_numpy()[::2]
    before = [0.0006575985231079769, -3.772295722762487e-05, -0.0016848316787696908]
    # the exact path's noise equals the fine grid's to rounding (2e-11 of its rms, above)
    np.testing.assert_allclose(noise[[10, 500, 1500]], before, rtol=1e-9)
