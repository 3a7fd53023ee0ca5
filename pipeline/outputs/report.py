"""The study folder: tables, ``study.json``, figures, and the report in Markdown and HTML.

The report is built once as a list of blocks (heading, paragraph, list, table, figure) and
rendered twice: ``report.md`` refers to the PNGs by relative path, ``report.html`` embeds them
(base64), so it is one self-contained file. Every file is written under a temporary name and
renamed into place.
"""

from __future__ import annotations

import base64
import html
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from pipeline.outputs.runfolder import json_ready, write_file_atomic


# ----------------------------------------------------------------------------------------------
# document model
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Block:
    """One element of the report.

    Attributes
    ----------
    kind : str
        ``"h1"``, ``"h2"``, ``"h3"``, ``"p"``, ``"list"``, ``"table"``, ``"figure"`` or
        ``"legend"``.
    text : str
        Heading or paragraph text, figure caption (Markdown emphasis ``**…**`` allowed).
    items : tuple
        List items (``"list"``), (header, rows) of a table, or (label, HTML colour, colour name)
        swatches of a legend.
    path : str
        Figure path relative to the study folder.
    """

    kind: str
    text: str = ""
    items: tuple = ()
    path: str = ""


def _cell(value) -> str:
    if value is None:
        return "–"
    if isinstance(value, bool | np.bool_):
        return "yes" if value else "no"
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        if not math.isfinite(value):
            return "–"
        if float(value).is_integer() and abs(value) < 1e9:
            return str(int(value))  # an altitude is 1520, not 1.52e+03
        return f"{value:.0f}" if abs(value) >= 1e4 else f"{value:.4g}"
    return str(value)


def table_block(frame: pd.DataFrame, formats: dict | None = None) -> Block:
    """A table block from a DataFrame (columns as headers).

    Parameters
    ----------
    frame : pandas.DataFrame
        Table to show.
    formats : dict, optional
        Column → format string (e.g. ``"{:.3f}"``) for the cells.
    """
    formats = formats or {}
    rows = []
    for _, row in frame.iterrows():
        cells = []
        for column in frame.columns:
            value = row[column]
            if (
                column in formats
                and isinstance(value, int | float | np.number)
                and not isinstance(value, bool | np.bool_)
                and np.isfinite(value)
            ):
                cells.append(formats[column].format(value))
            else:
                cells.append(_cell(value))
        rows.append(tuple(cells))
    return Block("table", items=(tuple(str(c) for c in frame.columns), tuple(rows)))


def _md_inline(text: str) -> str:
    return text.replace("|", "\\|")


def render_markdown(blocks) -> str:
    """Markdown of the blocks (figures by relative path).

    Parameters
    ----------
    blocks : sequence of Block
    """
    out: list[str] = []
    for block in blocks:
        if block.kind in ("h1", "h2", "h3"):
            out.append("#" * int(block.kind[1]) + " " + block.text)
        elif block.kind == "p":
            out.append(block.text)
        elif block.kind == "list":
            out.append("\n".join(f"- {item}" for item in block.items))
        elif block.kind == "table":
            header, rows = block.items
            lines = ["| " + " | ".join(_md_inline(h) for h in header) + " |"]
            lines.append("|" + "---|" * len(header))
            lines += ["| " + " | ".join(_md_inline(c) for c in row) + " |" for row in rows]
            out.append("\n".join(lines))
        elif block.kind == "figure":
            out.append(f"![{block.text}]({block.path})\n\n*{block.text}*")
        elif block.kind == "legend":
            out.append(
                block.text + " " + ", ".join(f"{label} ({name})" for label, _, name in block.items)
            )
        else:
            raise ValueError(
                "block kind must be h1, h2, h3, p, list, table, figure or legend, got "
                f"{block.kind!r}"
            )
    return "\n\n".join(out) + "\n"


#: Verdict words and their CSS class (coloured in the HTML report).
VERDICTS = {
    "not reproduced": "not-reproduced",
    "partly reproduced": "partly-reproduced",
    "reproduced": "reproduced",
    "not evaluated": "not-evaluated",
    "failed as it must": "reproduced",
    "did NOT fail": "not-reproduced",
}


def _html_inline(text: str) -> str:
    """HTML of the report's inline Markdown: `code`, **bold**, and verdict words coloured."""
    parts = html.escape(text, quote=False).split("`")
    if len(parts) % 2 == 0:  # an unpaired backtick stays text
        parts = [*parts[:-2], parts[-2] + "`" + parts[-1]]
    pieces = []
    for index, part in enumerate(parts):
        if index % 2:
            pieces.append(f"<code>{part}</code>")
        else:
            bold = part.split("**")
            pieces.append(
                _colour_verdicts(
                    "".join(f"<strong>{p}</strong>" if i % 2 else p for i, p in enumerate(bold))
                )
            )
    return "".join(pieces)


def _colour_verdicts(text: str) -> str:
    import re

    pattern = "|".join(re.escape(v) for v in VERDICTS)  # longest first: dict order above
    return re.sub(
        rf"(?<![\w-])({pattern})(?![\w-])",
        lambda m: f'<span class="{VERDICTS[m.group(1)]}">{m.group(1)}</span>',
        text,
    )


_CSS = """
body { font-family: sans-serif; max-width: 1150px; margin: 2em auto; line-height: 1.45;
       color: #222; }
table { border-collapse: collapse; margin: 1em 0; font-size: 0.88em; }
th, td { border: 1px solid #bbb; padding: 0.25em 0.5em; text-align: right; vertical-align: top; }
th { background: #eee; text-align: left; } td:first-child { text-align: left; }
td.text { text-align: left; } td.first { white-space: nowrap; }
code { background: #f3f3f3; padding: 0 0.2em; border-radius: 3px; font-size: 0.92em; }
figure { margin: 1.5em 0; } figure img { max-width: 100%; } figcaption { font-style: italic; }
.reproduced { color: #1a7f37; font-weight: bold; } .not-reproduced { color: #b42318; font-weight: bold; }
.partly-reproduced { color: #b54708; font-weight: bold; } .not-evaluated { color: #666; font-weight: bold; }
.swatch { display: inline-block; width: 1.6em; height: 0.8em; margin: 0 0.3em 0 0.8em;
          vertical-align: middle; }
"""


def _numeric(cell: str) -> bool:
    """A cell of numbers (right-aligned): digits with signs, ranges, brackets and units."""
    import re

    return bool(re.search(r"\d", cell)) and bool(
        re.fullmatch(r"[\s\d.,:+\-−–…/()\[\]×%±e]*(Hz|m/s|m|s|rad)?", cell)
    )


#: A table cell that is only one of these words is coloured (criteria results).
_RESULT_CLASSES = {
    "passed": "reproduced",
    "failed": "not-reproduced",
    "not measured": "not-evaluated",
}


def _html_cell(cell: str, index: int) -> str:
    if cell in _RESULT_CLASSES:
        return f'<td class="text"><span class="{_RESULT_CLASSES[cell]}">{cell}</span></td>'
    if index == 0:  # a case name stays on one line; a sentence wraps
        css = "first" if len(cell) <= 24 else "text"
        return f'<td class="{css}">{_html_inline(cell)}</td>'
    if _numeric(cell):
        return f"<td>{_html_inline(cell)}</td>"
    return f'<td class="text">{_html_inline(cell)}</td>'


def render_html(blocks, base_dir, title: str = "report") -> str:
    """Self-contained HTML of the blocks: figures embedded as base64 PNG.

    Parameters
    ----------
    blocks : sequence of Block
    base_dir : str or pathlib.Path
        Folder the figure paths are relative to.
    title : str, optional
        Page title.
    """
    base_dir = Path(base_dir)
    out = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f"<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>",
    ]
    for block in blocks:
        if block.kind in ("h1", "h2", "h3"):
            out.append(f"<{block.kind}>{_html_inline(block.text)}</{block.kind}>")
        elif block.kind == "p":
            out.append(f"<p>{_html_inline(block.text)}</p>")
        elif block.kind == "list":
            out.append(
                "<ul>" + "".join(f"<li>{_html_inline(i)}</li>" for i in block.items) + "</ul>"
            )
        elif block.kind == "table":
            header, rows = block.items
            head = "".join(f"<th>{_html_inline(h)}</th>" for h in header)
            body = "".join(
                "<tr>" + "".join(_html_cell(c, i) for i, c in enumerate(row)) + "</tr>"
                for row in rows
            )
            out.append(f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>")
        elif block.kind == "figure":
            path = base_dir / block.path
            if path.is_file():
                data = base64.b64encode(path.read_bytes()).decode("ascii")
                src = f"data:image/png;base64,{data}"
            else:
                src = html.escape(block.path)
            out.append(
                f'<figure><img src="{src}" alt="{html.escape(block.text)}">'
                f"<figcaption>{_html_inline(block.text)}</figcaption></figure>"
            )
        elif block.kind == "legend":
            swatches = "".join(
                f'<span class="swatch" style="background:{html.escape(colour)}"></span>'
                f"{html.escape(label)}"
                for label, colour, _ in block.items
            )
            out.append(f"<p>{_html_inline(block.text)}{swatches}</p>")
        else:
            raise ValueError(
                "block kind must be h1, h2, h3, p, list, table, figure or legend, got "
                f"{block.kind!r}"
            )
    out.append("</body></html>")
    return "\n".join(out) + "\n"


# ----------------------------------------------------------------------------------------------
# the study report
# ----------------------------------------------------------------------------------------------
def _fmt(value, digits: int = 3) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "–"
    return f"{value:.{digits}f}"


def _relative(path, base: Path) -> str:
    try:
        return os.path.relpath(path, base)
    except ValueError:  # another drive (Windows)
        return str(path)


#: Names of matplotlib's tab10 colours C0 … C9 (the heights' colours), for the Markdown legend.
_COLOUR_NAMES = ("blue", "orange", "green", "red", "purple", "brown", "pink", "grey", "olive",
                 "cyan")  # fmt: skip


def height_legend(study) -> Block:
    """The colour of each height in the study's figures, as a legend block.

    Parameters
    ----------
    study : pipeline.experiments.study.StudyResult
    """
    from matplotlib.colors import to_hex

    from pipeline.outputs.study_figures import height_colours

    items = []
    for height, colour in height_colours(study).items():
        index = int(colour[1:]) if colour.startswith("C") else 0
        items.append((f"{_cell(float(height))} m", to_hex(colour), _COLOUR_NAMES[index % 10]))
    return Block(
        "legend",
        "Colours of the heights in every figure (record a solid, b dashed):",
        items=tuple(items),
    )


def _cases_table(study) -> pd.DataFrame:
    rows = []
    for case in study.cases:
        turbulence = case.turbulence or {}
        airframe = case.airframe or {}
        switches = [k for k in ("penetration", "unsteady_lift", "bending_mode") if airframe.get(k)]
        bending = case.bending or {}
        rows.append(
            {
                "case": case.name,
                "status": case.status + (" (reused)" if case.reused else ""),
                "altitude [m]": case.altitude_m,
                "above ground [m]": case.altitude_m - case.ground_elevation_m,
                "TAS [m/s]": case.tas_mps,
                "σ_w process [m/s]": turbulence.get("sigma_w_mps", math.nan),
                "L_w [m]": turbulence.get("scale_length_m", math.nan),
                "strips": turbulence.get("spanwise_strips", math.nan),
                "airframe": ", ".join(switches) if switches else "rigid",
                "bending ζ": bending.get("damping_ratio", math.nan),
                "seed": case.seed,
                "record [s]": case.duration_s,
                "wall [s]": case.wall_time_s,
            }
        )
    return pd.DataFrame(rows)


def _slope_rows(study) -> pd.DataFrame:
    table = study.slopes
    rows = [
        {
            "case": r["case"],
            "n": f"{r['slope']:.3f}",
            "95 % interval": f"[{r['ci95_lo']:.3f}, {r['ci95_hi']:.3f}]",
            "se": f"{r['stderr']:.3f}",
            "expected se": f"{r['expected_stderr']:.3f}",
            "true vane gust n": _fmt(r["slope_truth_vane"]),
            "chain shift": f"{r['chain_shift']:+.3f}",
            "expected n (field)": _fmt(r["expected_slope"]),
        }
        for _, r in table.iterrows()
    ]
    for label, ens in (("mean, inverse variance", study.ensemble), ("mean, t", study.ensemble_t)):
        if ens is not None:
            rows.append(
                {
                    "case": f"**{label}**",
                    "n": f"{ens.slope:.3f}",
                    "95 % interval": f"[{ens.ci95[0]:.3f}, {ens.ci95[1]:.3f}]",
                    "se": f"{ens.stderr:.3f}",
                    "expected se": "",
                    "true vane gust n": "",
                    "chain shift": "",
                    "expected n (field)": "",
                }
            )
    return pd.DataFrame(rows)


def sigma_ratios(study) -> dict[str, float]:
    """Mean of simulated σ / TR-89 σ per compared Table 3 column (its heading as key).

    Parameters
    ----------
    study : pipeline.experiments.study.StudyResult
    """
    table = study.sigmas
    if table.empty:
        return {}
    ratio = table["sigma_mps"] / table["tr89_sigma_mps"]
    means = ratio.groupby(table["heading"], sort=False).mean()
    return {str(k): float(v) for k, v in means.items()}


def table3_frame(study) -> pd.DataFrame:
    """Table 3's layout: one row per height, our σ of each record with TR-89's in brackets.

    Column headings say which columns are calibrated (σ_w chosen to match them).

    Parameters
    ----------
    study : pipeline.experiments.study.StudyResult
    """
    table = study.sigmas
    if table.empty:
        return pd.DataFrame()
    columns = list(dict.fromkeys(zip(table["distribution"], table["heading"], table["basis"],
                                     strict=True)))  # fmt: skip
    rows = []
    for altitude, group in table.groupby("altitude_m", sort=True):
        row = {"height [m]": _cell(float(altitude))}
        for key, heading, basis in columns:
            cells = group[group["distribution"] == key]
            ours = " / ".join(_fmt(v, 2) for v in cells["sigma_mps"])
            tr89 = cells["tr89_sigma_mps"].iloc[0] if len(cells) else math.nan
            label = heading + (" [calibrated]" if basis == "calibrated" else "")
            row[label] = f"{ours} ({_fmt(tr89, 2)})"
        first = group[group["distribution"] == "time_above"]
        row["expected σ ± sd"] = (
            f"{first['expected_sigma_mps'].iloc[0]:.2f} ± {first['expected_sd_mps'].iloc[0]:.2f}"
            if len(first) and np.isfinite(first["expected_sigma_mps"].iloc[0])
            else "–"
        )
        rows.append(row)
    return pd.DataFrame(rows)


def reference_frame(study, f_max_hz: float = 10.0) -> pd.DataFrame:
    """Mean gain ratio and coherency difference of the estimates against the linear reference.

    Parameters
    ----------
    study : pipeline.experiments.study.StudyResult
    f_max_hz : float, optional
        Highest frequency listed [Hz].

    Returns
    -------
    pandas.DataFrame
        ``f [Hz]``, ``gain / reference``, ``coherency − reference`` (empty without references).
    """
    frames = []
    for case in study.ok_cases:
        table = case.spectra
        if table is None or "gain_reference" not in table:
            continue
        rows = table[(table["f_hz"] > 0) & (table["f_hz"] <= f_max_hz + 1e-9)]
        frames.append(
            pd.DataFrame(
                {
                    "f [Hz]": rows["f_hz"].to_numpy(),
                    "gain / reference": (rows["gain"] / rows["gain_reference"]).to_numpy(),
                    "coherency − reference": (
                        rows["coherency"] - rows.get("coherency_reference", np.nan)
                    ).to_numpy(),
                }
            )
        )
    if not frames:
        return pd.DataFrame()
    return pd.concat(frames).groupby("f [Hz]", as_index=False).mean()


def _verdict_table(study) -> pd.DataFrame:
    rows = []
    for finding in study.findings:
        decisive = [c for c in finding.criteria if c.criterion.decisive]
        rows.append(
            {
                "finding": str(finding.number),
                "TR-89": finding.claim,
                "verdict": finding.status,
                "decided by": "; ".join(
                    f"{c.criterion.text}: {_passed(c.passed)} ({c.measured})" for c in decisive
                ),
                "inputs that make part of it true": "; ".join(
                    f"`{b.input}`" for b in finding.by_construction
                )
                or "none",
            }
        )
    return pd.DataFrame(rows)


def _passed(value) -> str:
    return {True: "passed", False: "failed", None: "not measured"}[value]


def _criteria_table(finding) -> pd.DataFrame:
    return pd.DataFrame(
        [
            {
                "criterion (pre-registered)": c.criterion.text,
                "decisive": "yes" if c.criterion.decisive else "no",
                "measured": c.measured,
                "result": _passed(c.passed),
            }
            for c in finding.criteria
        ]
    )


def _basis_table(study) -> pd.DataFrame:
    rows = [
        {
            "finding": str(f.number),
            "input": f"`{b.input}`",
            "value": b.value,
            "what it makes true": b.effect,
        }
        for f in study.findings
        for b in f.by_construction
    ]
    return pd.DataFrame(rows)


def _controls_table(study) -> pd.DataFrame:
    rows = []
    for control in study.controls:
        row = {
            "control": control.name,
            "what it changes": control.changes,
            "must fail": ", ".join(str(n) for n in control.must_fail),
        }
        for number in sorted(control.verdicts):
            verdict = control.verdicts[number]
            row[f"finding {number}"] = f"**{verdict}**" if number in control.must_fail else verdict
        row["outcome"] = "failed as it must" if control.failed_as_it_must else "did NOT fail"
        rows.append(row)
    return pd.DataFrame(rows)


def _damping_table(study) -> pd.DataFrame:
    rows = []
    for case in study.ok_cases:
        bending = case.bending or {}
        derived = (case.summary.get("airframe") or {}).get("bending_damping") or {}
        if not bending:
            continue
        rows.append(
            {
                "case": case.name,
                "structural ζ_s": derived.get("structural", math.nan),
                "aerodynamic, quasi-steady": derived.get("aerodynamic_quasi_steady", math.nan),
                "k": derived.get("reduced_frequency", math.nan),
                "Re C(k)": derived.get("unsteady_factor", math.nan),
                "aerodynamic ζ_a": derived.get("aerodynamic", math.nan),
                "ζ used": bending.get("damping_ratio", math.nan),
                "source": bending.get("damping_source", "–"),
                "half-power width [Hz]": bending.get("half_power_width_hz", math.nan),
            }
        )
    return pd.DataFrame(rows)


#: The amplitude convention, as the report states it (docs/tr89.md has the same reasoning).
AMPLITUDE_CONVENTION = (
    "TR-89 Appendix B defines the amplitude count (振幅ひん度, shinpuku hindo) as the number of "
    "levels the signal passes upward from one maximum to the next, and calls that number the "
    "excursion's amplitude (振幅, shinpuku); the counter that receives it is numbered by it. The "
    "counted value is therefore the rise itself, A·Δw, with no halving (the report never speaks "
    "of a double amplitude, 全振幅 zen-shinpuku), and Table 3 gives a σ 'from the distribution' "
    "as for the others. Taking the rise as a Rayleigh amplitude, σ = Δw·sqrt(ΣN·A²/(2ΣN)), "
    "reproduces Table 3's amplitude column on the simulated gust; taking it as a peak-to-trough "
    "range of a narrow-band process, σ = Δw·sqrt(ΣN·A²/(8ΣN)), gives half of every TR-89 value, "
    "a discrepancy TR-89 would have had to remark on (it comments on the zero-crossing maxima, "
    "which deviate far less). So TR-89 used the first convention; both are tabled, the first "
    "compared with TR-89. Neither is a Gaussian identity for a broad-band gust: the first agrees "
    "with σ because the −5/3 gust's rises are about half of a narrow-band signal's."
)


def study_blocks(study, out_dir) -> list[Block]:
    """The report of a study as blocks (see :func:`render_markdown`, :func:`render_html`).

    Parameters
    ----------
    study : pipeline.experiments.study.StudyResult
    out_dir : str or pathlib.Path
        The study folder (paths in the report are relative to it).
    """
    out_dir = Path(out_dir)
    blocks: list[Block] = []
    add = blocks.append
    ran, failed = study.ok_cases, study.failed
    reused = [c.name for c in study.cases if c.reused]
    add(Block("h1", f"TR-89 reproduction: study {study.name}"))
    intro = (
        f"{len(study.cases)} scenarios from `{study.source}`: {len(ran)} ran, {len(failed)} "
        f"failed; {study.workers} worker process(es), {study.wall_time_s:.1f} s wall time. "
    )
    if reused:
        intro += (
            f"{len(reused)} of {len(study.cases)} cases were reused from an earlier run of the "
            f"same resolved scenario (their run folders were not flown again: "
            f"{', '.join(reused)}); `--fresh` recomputes every case. "
        )
    else:
        intro += "Every case was flown in this run. "
    intro += (
        "Each case's run folder is under `runs/`. Methods, assumptions and the pre-registered "
        "criteria: `docs/tr89.md`."
    )
    add(Block("p", intro))
    add(Block("h2", "Verdicts"))
    add(
        Block(
            "p",
            "Each verdict is a function of the measured numbers only, by criteria written before "
            "any run (`docs/tr89.md`, `pipeline.experiments.study.CLAIMS`): a decisive criterion "
            "failed gives not reproduced, every criterion passed gives reproduced, anything "
            "between gives partly reproduced. The last column names the scenario inputs that make "
            "part of the finding true by construction; what remains could have failed.",
        )
    )
    add(table_block(_verdict_table(study)))
    add(Block("h2", "Findings (could have failed)"))
    for finding in study.findings:
        add(Block("h3", f"Finding {finding.number}: {finding.status}"))
        add(Block("p", f"**TR-89:** {finding.claim}"))
        if finding.criteria:
            add(table_block(_criteria_table(finding)))
        if finding.emergent:
            add(
                Block(
                    "p",
                    "**Emergent (measured, could have come out otherwise):** "
                    + "; ".join(finding.emergent)
                    + ".",
                )
            )
        add(Block("p", f"**Numbers:** {finding.evidence}"))
    add(Block("h2", "Consistency checks (true by construction)"))
    add(
        Block(
            "p",
            "These parts of the findings hold because of the scenarios' inputs, not because the "
            "pipeline found them: they check that the simulation does what it was told, and they "
            "could not have failed in any other way. They are not evidence for TR-89's claims.",
        )
    )
    basis = _basis_table(study)
    if not basis.empty:
        add(table_block(basis))
    add(Block("h2", "Negative controls"))
    if study.controls:
        add(
            Block(
                "p",
                f"{len(study.controls)} controls were run: the same cases with one input changed so "
                "that the findings in 'must fail' have to come out not reproduced (each control is a "
                "study of its own under `controls/<name>/`). "
                + (
                    "Every control failed as it must: each of those findings' criteria can fail."
                    if all(c.failed_as_it_must for c in study.controls)
                    else "Not every control failed as it must: the findings of a control that did "
                    "NOT fail have criteria that cannot tell the change apart."
                ),
            )
        )
        add(table_block(_controls_table(study)))
    else:
        add(
            Block(
                "p",
                "No negative controls were run with this study. `gustpipe study scenarios/tr89/ "
                "--controls scenarios/tr89_controls/` runs the cases once more per control, each "
                "with one input changed so that specific findings must fail.",
            )
        )
    if failed:
        add(Block("h2", "Failed cases"))
        add(
            table_block(
                pd.DataFrame(
                    [
                        {"case": c.name, "file": c.source, "error": f"{c.error_type}: {c.error}"}
                        for c in failed
                    ]  # fmt: skip
                )
            )
        )
    add(Block("h2", "Cases"))
    add(table_block(_cases_table(study), {"wall [s]": "{:.1f}", "σ_w process [m/s]": "{:.3f}",
                                          "bending ζ": "{:.3f}", "L_w [m]": "{:.1f}"}))  # fmt: skip
    add(height_legend(study))
    damping = _damping_table(study)
    if not damping.empty:
        add(Block("h2", "Wing bending damping"))
        add(
            Block(
                "p",
                "The mode's damping is derived per case, not typed in: structural ζ_s (cited, "
                "Fearnow, NACA 1952) plus the lifting line's quasi-steady aerodynamic damping of "
                "the mode times Re C(k), Theodorsen's function at the mode's reduced frequency on "
                "the mean chord (`docs/airframe.md`). A half-power width 2ζf_n at least the "
                "frequency step 1/(2hΔt) of the analysis (0.5 Hz at h = 100) resolves the P_aa "
                "peak.",
            )
        )
        add(
            table_block(
                damping, {c: "{:.3f}" for c in damping.columns if c not in ("case", "source")}
            )
        )
    add(Block("h2", "Spectral slope (finding 1)"))
    if not study.slopes.empty:
        add(table_block(_slope_rows(study)))
    if study.scatter is not None:
        s = study.scatter
        add(
            Block(
                "p",
                f"Expected scatter of one slope for these records (Whittle information): "
                f"{s.expected_se:.3f}; the fits' own standard errors {s.reported_se:.3f} (rms); "
                f"observed sd of the {s.n_records} slopes {s.observed_sd:.3f} (ratio "
                f"{s.observed_sd / s.expected_se:.2f}, 95 % range {s.sd_ratio_interval[0]:.2f}–"
                f"{s.sd_ratio_interval[1]:.2f}: {'consistent' if s.consistent else 'not consistent'}"
                f"). Cochran's Q p = {s.cochran_p:.2f}. Reconstructed minus true vane gust slope: "
                f"{s.mean_chain_shift:+.3f} ± {s.chain_shift_se:.3f}.",
            )
        )
    add(Block("figure", "Slopes with 95 % intervals (× true vane gust)", path="figures/slopes.png"))
    add(
        Block(
            "figure", "Gust spectra of all cases with the Ω axis", path="figures/gust_spectra.png"
        )
    )
    add(Block("h2", "σ per distribution (Table 3)"))
    frame = table3_frame(study)
    if not frame.empty:
        add(table_block(frame))
        add(
            Block(
                "p",
                "Cells: σ [m/s] of records a / b, TR-89's value in brackets. Columns marked "
                "[calibrated] are inputs: each scenario's σ_w was chosen so that a 15 s record's "
                "expected σ (after the instruments' high-pass) is the mean of TR-89's time-above "
                "and level-crossing σ at its height, so their agreement with TR-89 is the "
                "calibration, not a result. 'expected σ ± sd': that Gaussian theory for the "
                "record, and the scatter between records.",
            )
        )
    ratios = sigma_ratios(study)
    if ratios:
        calibrated = set(study.sigmas.loc[study.sigmas["basis"] == "calibrated", "heading"])
        add(
            Block(
                "p",
                "Simulated / TR-89 σ, mean over the records: "
                + ", ".join(
                    f"{name} {value:.2f}" + (" (calibrated)" if name in calibrated else "")
                    for name, value in ratios.items()
                )
                + ".",
            )
        )
    add(Block("h3", "The amplitude convention"))
    add(Block("p", AMPLITUDE_CONVENTION))
    add(Block("figure", "σ per distribution against TR-89 Table 3 (open markers: calibrated)",
              path="figures/sigma_table.png"))  # fmt: skip
    add(Block("h2", "Frequency response (findings 2–4)"))
    invalid = {c.name: c.invalid_hz for c in ran if getattr(c, "invalid_hz", None)}
    peak_invalid = {
        c.name: [f for f in (getattr(c, "invalid_hz", None) or []) if 5.5 <= f <= 7.5] for c in ran
    }
    peak_invalid = {k: v for k, v in peak_invalid.items() if v}
    if invalid:
        add(
            Block(
                "p",
                "Estimates the spectral stage marked invalid (no valid estimate there; the "
                "study's tables and findings leave them out): "
                + "; ".join(
                    f"{name}: {', '.join(_cell(f) for f in freqs)} Hz"
                    for name, freqs in invalid.items()
                )
                + "."
                + (
                    " **The bending peak is not validly estimated in "
                    + ", ".join(peak_invalid)
                    + ".**"
                    if peak_invalid
                    else " The bending peak (5.5–7.5 Hz) is validly estimated in every case."
                ),
            )
        )
    add(
        Block(
            "figure",
            "TR-89 Fig. 5 with every case, coloured by height",
            path="figures/fig5_overlay.png",
        )
    )
    if study.frf is not None:
        add(Block("figure", "Response by height below 4 Hz and the homogeneity test",
                  path="figures/frf_homogeneity.png"))  # fmt: skip
        frame = study.frf.to_pandas()
        keep = ["f_hz", "p_between", "chi2_within"] + [
            c for c in frame.columns if c.startswith("gain_") and "_sd_" not in c
        ]
        add(table_block(frame[keep], {"f_hz": "{:.1f}", "p_between": "{:.3g}"}))
    reference = reference_frame(study)
    if not reference.empty:
        add(
            Block(
                "p",
                "Estimates against the runs' linear reference (the exact response of the simulated "
                "airframe, `gain_reference` and `coherency_reference` of spectra.parquet): mean over "
                "the cases of |Â|/|A_ref| and γ̂² − γ²_ref per frequency.",
            )
        )
        add(table_block(reference, {c: "{:.2f}" for c in reference.columns}))
    add(Block("h3", "Fig. 5 of each case"))
    for case in ran:
        if case.run_dir:
            path = Path(case.run_dir) / "figures" / "fig5_response.png"
            if path.is_file():
                add(Block("figure", f"Fig. 5, {case.name}", path=_relative(path, out_dir)))
    add(Block("h2", "Counting meter (findings 5–6, Figs. 6–10)"))
    add(
        Block(
            "figure",
            "Normalised distributions of every case (Figs. 6–10)",
            path="figures/distributions.png",
        )
    )
    add(Block("h2", "Dead band (finding 7, Figs. 11–14)"))
    if not study.deadband.empty:
        mean = study.deadband.groupby("deadband_over_sigma").mean(numeric_only=True).reset_index()
        mean = mean[
            ["deadband_over_sigma", "n_co_ratio", "sum_np_ratio", "sigma_c_ratio", "sigma_p_ratio"]
        ]
        add(table_block(mean, {c: "{:.3f}" for c in mean.columns}))
    add(
        Block(
            "figure",
            "Dead-band study, every case and the mean (Figs. 11–14)",
            path="figures/deadband.png",
        )
    )
    if not study.segment_summary.empty:
        add(Block("h2", "Record length: 15 s segments of the long records"))
        add(table_block(study.segment_summary, {c: "{:.3f}" for c in study.segment_summary.columns
                                                if c not in ("case", "n_segments")}))  # fmt: skip
        add(
            Block(
                "p",
                "Each long record cut into 15 s segments: the sd of the segment slopes is the "
                "scatter TR-89's 15 s records had; the whole record's slope carries a standard "
                "error smaller by about sqrt(number of segments).",
            )
        )
        add(Block("figure", "15 s segments against the whole record", path="figures/segments.png"))
    add(Block("h2", "Files"))
    add(
        Block(
            "list",
            items=(
                "`slopes.csv`: slope per case; `sigma_table.csv`: σ per case and distribution with "
                "TR-89's and whether it is calibrated; `frf_homogeneity.csv`; `deadband.csv`; "
                "`segments.csv` (long records)",
                "`study.json`: every number of this report, the findings with their criteria and "
                "basis, the controls",
                "`runs/<case>/`: run folders (scenario.yaml, timeseries/spectra/counts.parquet, "
                "summary.json, figures/, recording.rrd — `gustpipe view runs/<case>`)",
                "`controls/<name>/`: the negative controls' studies and their scenarios, when run",
            ),
        )
    )
    return blocks


def write_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` under a temporary name and rename it into place.

    Parameters
    ----------
    path : pathlib.Path
        Target file.
    data : bytes
        Its content.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    write_file_atomic(path, lambda staging: staging.write_bytes(data))


def _write_csv(frame: pd.DataFrame, path: Path) -> None:
    write_atomic(path, frame.to_csv(index=False).encode("utf-8"))


def write_study_folder(study, out_dir, dpi: int = 110) -> Path:
    """Write the study's tables, figures, ``study.json``, ``report.md`` and ``report.html``.

    Parameters
    ----------
    study : pipeline.experiments.study.StudyResult
    out_dir : str or pathlib.Path
        Study folder (created; the run folders are already under ``runs/``).
    dpi : int, optional
        Resolution of the PNGs [dots per inch].

    Returns
    -------
    pathlib.Path
        The study folder.
    """
    out_dir = Path(out_dir)
    figures_dir = out_dir / "figures"
    figures_dir.mkdir(parents=True, exist_ok=True)
    _write_csv(study.slopes, out_dir / "slopes.csv")
    _write_csv(study.sigmas, out_dir / "sigma_table.csv")
    if study.frf is not None:
        _write_csv(study.frf.to_pandas(), out_dir / "frf_homogeneity.csv")
    _write_csv(study.deadband, out_dir / "deadband.csv")
    if not study.segments.empty:
        _write_csv(study.segments, out_dir / "segments.csv")
    for name, figure in study.figures().items():
        write_file_atomic(
            figures_dir / f"{name}.png",
            lambda staging, figure=figure: figure.savefig(staging, dpi=dpi, format="png"),
        )
    text = json.dumps(json_ready(study.to_dict()), indent=2, allow_nan=False) + "\n"
    write_atomic(out_dir / "study.json", text.encode("utf-8"))
    blocks = study_blocks(study, out_dir)
    write_atomic(out_dir / "report.md", render_markdown(blocks).encode("utf-8"))
    page = render_html(blocks, out_dir, title=f"TR-89 study {study.name}")
    write_atomic(out_dir / "report.html", page.encode("utf-8"))
    return out_dir
