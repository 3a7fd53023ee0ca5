"""python-control style: every public argument is documented, and unknown arguments are rejected
(no public callable swallows keywords it does not know)."""

from __future__ import annotations

import importlib
import inspect
import re

import pytest

MODULES = [
    "pipeline.flight",
    "pipeline.scenario",
    "pipeline.experiments.gust",
    "pipeline.instruments",
    "pipeline.reconstruct",
    "pipeline.atmosphere.spectra",
    "pipeline.atmosphere.altitude",
    "pipeline.atmosphere.synthesis",
    "pipeline.atmosphere.stations",
    "pipeline.atmosphere.discrete",
    "pipeline.analysis.spectral",
    "pipeline.analysis.slope",
    "pipeline.analysis.counting",
    "pipeline.outputs.runfolder",
    "pipeline.outputs.viewer",
    "pipeline.documents",
    "pipeline.interrupts",
    "pipeline.outputs.recording",
    "pipeline.outputs.figures",
    "pipeline.outputs.report",
    "pipeline.outputs.study_figures",
    "pipeline.experiments.study.statistics",
    "pipeline.experiments.study.cases",
    "pipeline.experiments.study.findings",
    "pipeline.experiments.study.result",
    "pipeline.experiments.study.runner",
    "pipeline.experiments.study.controls",
    "pipeline.experiments.study.command",
    "pipeline.sweep.command",
    "pipeline.sweep.spec",
    "pipeline.sweep.execute",
    "pipeline.sweep.index",
    "pipeline.results",
    "pipeline.airframe.planform",
    "pipeline.airframe.unsteady",
    "pipeline.airframe.bending",
    "pipeline.airframe.model",
    "pipeline.airframe.hooks",
    "pipeline.airframe.reference",
    "pipeline.experiments.engine",
    "pipeline.analysis.identify",
    "pipeline.analysis.identify.model",
    "pipeline.analysis.identify.discrete",
    "pipeline.analysis.identify.fit",
    "pipeline.analysis.identify.static",
    "pipeline.analysis.identify.step",
    "pipeline.analysis.identify.sine",
    "pipeline.analysis.identify.random_signal",
    "pipeline.analysis.identify.linearity",
    "pipeline.analysis.identify.resonance",
    "pipeline.data",
    "pipeline.turbojet.gas", "pipeline.turbojet.maps", "pipeline.turbojet.cycle", "pipeline.turbojet.linear", "pipeline.turbojet.simulate", "pipeline.turbojet.testcell", "pipeline.turbojet.tools.steady_line",
    "pipeline.turbojet.instruments",
    "pipeline.turbojet.linear_plant",
    "pipeline.experiments.engine_plants",
    "pipeline.experiments.tr238",
    "pipeline.outputs.engine_report",
    "pipeline.flight_record",
    "pipeline.experiments.recorded",
    "pipeline.experiments.recorded_scenario",
    "pipeline.experiments.engine_scenario",
]


def _public_callables():
    for module_name in MODULES:
        module = importlib.import_module(module_name)
        for name, obj in vars(module).items():
            if name.startswith("_") or getattr(obj, "__module__", None) != module_name:
                continue
            if inspect.isfunction(obj):
                yield f"{module_name}.{name}", obj
            elif inspect.isclass(obj) and not issubclass(obj, BaseException):
                if hasattr(obj, "model_fields"):  # pydantic models: fields are documented in docs/
                    continue
                for method_name, method in vars(obj).items():
                    if method_name.startswith("_") or not inspect.isfunction(method):
                        continue
                    yield f"{module_name}.{name}.{method_name}", method


CALLABLES = sorted(_public_callables(), key=lambda item: item[0])


def _documented_names(doc: str) -> set[str]:
    section = re.search(r"Parameters\n\s*-+\n(.*?)(\n\s*\n\s*[A-Z][a-z]+\n\s*-+\n|\Z)", doc, re.S)
    if not section:
        return set()
    names = set()
    for line in section.group(1).splitlines():
        match = re.match(r"\s*([A-Za-z_][A-Za-z0-9_, ]*?)\s*:", line)
        if match:
            names.update(part.strip() for part in match.group(1).split(","))
    return names


@pytest.mark.parametrize(("qualname", "func"), CALLABLES, ids=[q for q, _ in CALLABLES])
def test_public_arguments_documented_and_no_catch_all(qualname, func):
    signature = inspect.signature(func)
    assert not any(p.kind is p.VAR_KEYWORD for p in signature.parameters.values()), (
        f"{qualname} accepts **kwargs: unknown arguments would pass silently"
    )
    parameters = [n for n in signature.parameters if n not in ("self", "cls")]
    if not parameters:
        return
    documented = _documented_names(inspect.getdoc(func) or "")
    missing = [n for n in parameters if n not in documented]
    assert not missing, f"{qualname}: parameters not documented: {missing}"


def test_unknown_keyword_rejected():
    from pipeline.analysis import spectral
    from pipeline.atmosphere import psd

    with pytest.raises(TypeError):
        psd("von_karman", 0.1, 1.0, 580.0, colour="w")
    with pytest.raises(TypeError):
        spectral.akaike([0.0] * 300, [0.0] * 300, 0.01, lag=10)
