"""The findings report of an engine run: ``report.md``, ``report.html`` and ``findings.json``.

Renders a findings document (:func:`pipeline.experiments.tr238.report_document`: plain data,
computed from ``summary.json`` only) into the run folder: the verdicts of TR-238's findings on
the engine and on each negative control, the settings beside TR-238's, the instruments and
their corrections, the numbers per operating speed beside TR-238's, each finding's criterion,
checks and numbers, and the run's figures. The document model and its Markdown/HTML
rendering are the study report's (:mod:`pipeline.outputs.report`); this module only arranges
the engine's.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pandas as pd

from pipeline.outputs.report import Block, render_html, render_markdown, table_block
from pipeline.outputs.runfolder import json_ready

__all__ = ["findings_blocks", "write_findings_report"]

#: Figures of the run shown in the report, with their captions.
_FIGURES = (
    (
        "methods_vs_speed",
        "The four methods against operating speed (TR-238 Figs. 31–36 layout): T_E, K_E and dead "
        "time of the speed (step acceleration ▲ and deceleration ▼ hollow), gain, lead and "
        "second lag of each output. Instrumented outputs are shown corrected (instrument lag "
        "removed).",
    ),
    ("frequency_response_speed_rpm", "Frequency response of the speed (TR-238 Figs. 17, 25)."),
    ("frequency_response_thrust_n", "Frequency response of the thrust (TR-238 Figs. 18, 26)."),
    ("frequency_response_p3_pa", "Frequency response of p3 (TR-238 Figs. 19, 27)."),
    (
        "frequency_response_t5_k",
        "Frequency response of T5 (TR-238 Figs. 20, 28), corrected for the thermocouple.",
    ),
    ("frequency_response_t4_k", "Frequency response of T4, corrected for the thermocouple."),
    (
        "impulse_response",
        "Impulse response of the speed (random-signal method; TR-238 Figs. 21–24).",
    ),
)


def _number(value, error=None, digits: int = 4) -> str:
    if value is None or not math.isfinite(value):
        return "–"
    text = f"{value:.{digits}g}"
    if error:
        text += f" ± {error:.2g}"
    return text


def _passed(value) -> str:
    return {True: "yes", False: "no", None: "–"}[value]


def _verdict_table(document: dict) -> pd.DataFrame:
    controls = document["controls"]
    rows = []
    for finding in document["findings"]:
        number = finding["number"]
        row = {
            "finding": f"{number}",
            "TR-238 (short)": finding["title"],
            "basis": finding["basis"].replace("_", " "),
            "engine": finding["verdict"],
        }
        for name, control in controls.items():
            verdict = next(f["verdict"] for f in control["findings"] if f["number"] == number)
            mark = " (must fail)" if number in control["must_fail"] else ""
            row[name] = verdict + mark
        rows.append(row)
    return pd.DataFrame(rows)


def _numbers_table(document: dict) -> pd.DataFrame:
    speeds = document["operating_speeds"]
    unit = document["speed_unit"]
    rows = []
    for row in document["numbers"]:
        entry = {"quantity": row["quantity"], "unit": row["unit"]}
        for speed, value, error in zip(speeds, row["values"], row["standard_errors"], strict=True):
            entry[f"{speed:g} {unit}"] = _number(value, error)
        reference = [v for v in row["tr238"] if v is not None]
        if not reference:
            entry["TR-238"] = row["tr238_note"] or "–"
        elif len(set(reference)) == 1 and len(reference) == len(speeds):
            entry["TR-238"] = f"{reference[0]:g} ({row['tr238_note']})"
        else:
            entry["TR-238"] = (
                ", ".join(f"{v:g} at {s:g}" for s, v in zip(speeds, row["tr238"], strict=True) if v)
                + f" ({row['tr238_note']})"
            )
        rows.append(entry)
    return pd.DataFrame(rows)


def _rows_table(finding: dict, speeds, unit: str) -> pd.DataFrame:
    rows = []
    for row in finding["rows"]:
        entry = {"quantity": row["label"]}
        for speed, value, error in zip(speeds, row["values"], row["standard_errors"], strict=True):
            entry[f"{speed:g} {unit}"] = _number(value, error)
        rows.append(entry)
    return pd.DataFrame(rows)


def _checks_table(finding: dict) -> pd.DataFrame:
    return pd.DataFrame(
        [
            {"check": c["statement"], "passed": _passed(c["passed"]), "numbers": c["detail"] or "–"}
            for c in finding["checks"]
        ]
    )


_CORRECTIONS = {
    "none": "none",
    "known": "held in series while fitting (App. 1)",
    "sine": "found by the sine fits with T_E held, then held in the others (§6)",
    "each": "found by each method's fit with T_E held (§6)",
}


def _instruments_table(document: dict) -> pd.DataFrame:
    rows = []
    for name, entry in document["instruments"].items():
        lags = [v for v in entry["lag_s"] if v is not None]
        rows.append(
            {
                "output": name,
                "instrument": entry["description"],
                "lag [s]": ", ".join(f"{v:g}" for v in dict.fromkeys(lags)) or "0",
                "lag known": "yes" if entry["lag_known"] else "no",
                "noise 1σ": f"{entry['noise_std']:g} {entry['unit']}",
                "correction": _CORRECTIONS[
                    "none"
                    if not lags or not any(lags)
                    else ("known" if entry["lag_known"] else entry.get("found_by", "each"))
                ],
            }
        )
    return pd.DataFrame(rows)


def findings_blocks(document: dict) -> list[Block]:
    """The report as blocks (:class:`pipeline.outputs.report.Block`).

    Parameters
    ----------
    document : dict
        A findings document (:func:`pipeline.experiments.tr238.report_document`).
    """
    speeds = document["operating_speeds"]
    unit = document["speed_unit"]
    k = document["k_sigma"]
    plant = document["plant"]["model"]
    blocks = [
        Block(
            "h1",
            f"TR-238's findings on {plant} ({document['engine_type']}): {document['scenario']}",
        ),
        Block(
            "p",
            "NAL TR-238 (1971) predicted the JR100H lift jet's transfer functions from its "
            "static performance and measured them by steps, sines and random signals. This run "
            f"applies the four methods with TR-238's settings to the plant {plant} at "
            f"{', '.join(f'{s:g}' for s in speeds)} {unit}, and judges each finding by a "
            "criterion fixed in code before the run (pipeline/experiments/tr238.py, "
            "docs/turbojet.md): values differ when more than "
            f"{k:g} combined standard errors apart (the methods' stated 1σ; the static "
            "prediction counts as exact). TR-238's own T_E, K_E and leads were plotted (Figs. "
            "31–36) and are lost in the OCR of the report; its text keeps the claims and a few "
            "numbers (dead time, instrument lags), printed beside ours.",
        ),
        Block(
            "p",
            "**Basis**: by construction where a model input makes the finding true whatever "
            "is measured (then the test is whether the methods recover it), emergent where "
            "the measurement could have come out otherwise. Each control is the same "
            "experiment on an engine for which the findings marked (must fail) have to come "
            "out not reproduced.",
        ),
        Block("h2", "Verdicts"),
        table_block(_verdict_table(document)),
    ]
    controls = document["controls"]
    if controls:
        lines = []
        for name, control in controls.items():
            outcome = "failed as it must" if control["fails_as_required"] else "did NOT fail"
            must = ", ".join(str(n) for n in control["must_fail"])
            lines.append(
                f"**{name}** ({control['engine_type']}; methods {', '.join(control['methods'])}): "
                f"{control['description']}. Finding {must}: {outcome}."
            )
        blocks.append(Block("list", items=tuple(lines)))
    blocks += [
        Block("h2", "Settings"),
        table_block(pd.DataFrame(document["settings"]).rename(columns={"tr238": "TR-238"})),
    ]
    if document["instruments"]:
        blocks += [
            Block("h2", "Instruments and their corrections"),
            table_block(_instruments_table(document)),
        ]
    blocks += [
        Block("h2", "Numbers per operating speed"),
        Block(
            "p",
            "Mean ± 1σ standard error (from each fit's residual; the step values the mean of the "
            "two steps of that direction). Instrumented outputs are the engine's, the "
            "instrument's lag taken out as TR-238 did.",
        ),
        table_block(_numbers_table(document)),
    ]
    lost = document.get("lost") or {}
    if lost:
        blocks.append(
            Block(
                "list",
                items=tuple(
                    f"TR-238 {entry['where']}: {entry['what']} (the OCR keeps the caption only)"
                    for entry in lost.values()
                ),
            )
        )
    for finding in document["findings"]:
        blocks += [
            Block("h2", f"Finding {finding['number']}: {finding['title']}"),
            Block("p", f"**TR-238** ({finding['source']}): {finding['claim']}"),
            Block("p", f"**Criterion**: {finding['criterion']}"),
            Block(
                "p", f"**Basis**: {finding['basis'].replace('_', ' ')}: {finding['basis_note']}."
            ),
            table_block(_checks_table(finding)),
        ]
        if finding["rows"]:
            blocks.append(table_block(_rows_table(finding, speeds, unit)))
        blocks.append(Block("p", f"**Verdict on the engine**: **{finding['verdict']}**."))
        for name, control in controls.items():
            mine = next(f for f in control["findings"] if f["number"] == finding["number"])
            if finding["number"] in control["must_fail"]:
                blocks.append(
                    Block(
                        "p",
                        f"Control **{name}** (must fail): **{mine['verdict']}** — "
                        + "; ".join(
                            f"{c['statement']}: {_passed(c['passed'])} ({c['detail'] or '–'})"
                            for c in mine["checks"]
                        ),
                    )
                )
    shown = [(name, text) for name, text in _FIGURES if name in document["figures"]]
    if shown:
        blocks.append(Block("h2", "Figures"))
        blocks += [Block("figure", text, path=f"figures/{name}.png") for name, text in shown]
    versions = document.get("versions") or {}
    if versions:
        blocks.append(
            Block("p", "Versions: " + ", ".join(f"{k} {v}" for k, v in versions.items()) + ".")
        )
    return blocks


def write_findings_report(document: dict, folder: str | Path) -> Path:
    """Write ``findings.json``, ``report.md`` and ``report.html`` into a run folder.

    The folder is the run folder being assembled (figures already in ``figures/``): the HTML
    embeds them.

    Parameters
    ----------
    document : dict
        A findings document (:func:`pipeline.experiments.tr238.report_document`).
    folder : str or pathlib.Path
        The run folder.

    Returns
    -------
    pathlib.Path
        ``report.html``.
    """
    folder = Path(folder)
    (folder / "findings.json").write_text(
        json.dumps(json_ready(document), indent=2, allow_nan=False) + "\n", encoding="utf-8"
    )
    blocks = findings_blocks(document)
    (folder / "report.md").write_text(render_markdown(blocks), encoding="utf-8")
    html_path = folder / "report.html"
    title = f"TR-238 findings: {document['scenario']}"
    html_path.write_text(render_html(blocks, folder, title), encoding="utf-8")
    return html_path
