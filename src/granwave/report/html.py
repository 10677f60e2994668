"""reproduce.html: the reproduction as one self-contained page a referee reads in a browser, with no server.

Per figure of the report: what the report states and where, granwave's value under each parameter set and
each modelling choice, the verdict with its cause and evidence, and the family's figures inline (PNG as data
URIs).  Above them, a chart of the verdicts by pillar.  Nothing is fetched: no script, no link, no remote image.
"""

from __future__ import annotations

import base64
import io
import json
from html import escape
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

# a colour per verdict class for the chart and the badges: agreement green, the report's own conflicts violet,
# what the text leaves open amber, missing physics red, what no model could fail grey
COLOURS = {"agrees": "#2e7d32", "disagrees: report inconsistent": "#6a1b9a", "disagrees: set-up": "#f9a825",
           "disagrees: measure": "#ef6c00", "disagrees: physics missing": "#c62828",
           "disagrees: unexplained": "#000000", "calibration target: met": "#81c784",
           "calibration target: missed": "#e57373", "holds by construction": "#9e9e9e", "arithmetic": "#bdbdbd",
           "input": "#90caf9", "not reproduced": "#eceff1"}


def pillar_of(row_id: str) -> str:
    """The pillar (reproduce's family: granular, transfer, porous, rock, dbt) whose run computes ``row_id``."""
    from granwave.report.reproduce import _handlers

    return next((name for name, (prefixes, _) in _handlers().items() if row_id.startswith(prefixes)), "other")


def summary_chart(rows) -> Figure:
    """Stacked bars: how many figures of each pillar have each verdict."""
    from granwave.report.reproduce import VERDICTS

    pillars = list(dict.fromkeys(pillar_of(r.id) for r in rows))
    fig = Figure(figsize=(8, 0.6 + 0.45 * len(pillars)), dpi=110)
    ax = fig.subplots()
    left = np.zeros(len(pillars))
    for v in VERDICTS:
        n = np.array([sum(r.verdict == v and pillar_of(r.id) == p for r in rows) for p in pillars], float)
        if n.any():
            ax.barh(pillars, n, left=left, color=COLOURS[v], label=v, edgecolor="white")
            left += n
    ax.invert_yaxis()
    ax.set_xlabel("figures of the report")
    ax.legend(fontsize=7, ncol=3, loc="upper center", bbox_to_anchor=(0.5, -0.35 - 0.1 / len(pillars)),
              frameon=False)
    fig.tight_layout()
    return fig


def _png(fig: Figure) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", bbox_inches="tight")
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode("ascii")


def _file_png(path: Path) -> str:
    return "data:image/png;base64," + base64.b64encode(Path(path).read_bytes()).decode("ascii")


def _value(x, unit: str) -> str:
    from granwave.report.reproduce import with_unit

    if x is None or isinstance(x, (bool, int, float, np.bool_, np.floating)):
        return escape(with_unit(x, unit))
    return escape(str(x))


def _table(head, body) -> str:
    return ("<table><tr>" + "".join(f"<th>{escape(str(h))}</th>" for h in head) + "</tr>"
            + "".join("<tr>" + "".join(f"<td>{c}</td>" for c in row) + "</tr>" for row in body) + "</table>")


def _row(r, figures_of: dict[str, list[str]]) -> str:
    from granwave.report.reproduce import relative

    family = r.id.split(".")[0]
    badge = f'<span class="verdict" style="background:{COLOURS.get(r.verdict, "#fff")}">{escape(r.verdict)}</span>'
    values = [("report set (computed)", r.computed)] + [(k, v) for k, v in r.variants.items() if k != "report"]
    values += [(f"choice: {k}", v) for k, v in r.sensitivity.items()]
    if "speeds" in r.extra:
        values += [(f"measure: {k}", v) for k, v in r.extra["speeds"].items()]
    body = [[escape(k), _value(v, r.unit), escape(relative(_diff(r.measured, v)))] for k, v in values]
    parts = [f'<section id="{escape(r.id)}" data-verdict="{escape(r.verdict)}">',
             f"<h3><code>{escape(r.id)}</code> {badge}</h3>",
             f"<p class=quote>{escape(r.what)}: <b>{_value(r.measured, r.unit)}</b> "
             f"<span class=place>({escape(r.extra.get('place', ''))})</span></p>",
             _table(["granwave", "value", "difference"], body)]
    if r.cause:
        parts.append(f"<p><b>Why:</b> {escape(r.cause)}</p>")
    if isinstance(r.evidence, dict):
        parts.append(f"<p><b>Where the report conflicts with itself:</b> {escape(r.evidence['where'])}</p>"
                     f"<pre>{escape(json.dumps(r.evidence['numbers'], indent=1, default=float))}</pre>")
    parts.append(f"<p><b>How it was read:</b> {escape(r.measure or '—')}</p>")
    if r.reason:
        parts.append(f"<p>{escape(r.reason)}</p>")
    if r.measure_value is not None:
        parts.append(f"<details><summary>values behind it</summary><pre>"
                     f"{escape(json.dumps(r.measure_value, indent=1, default=float))}</pre></details>")
    if figures_of.get(family):
        parts.append("<p>Figures: " + ", ".join(f'<a href="#fig-{escape(n)}">{escape(n)}</a>'
                                               for n in figures_of[family]) + "</p>")
    return "\n".join(parts + ["</section>"])


def _diff(measured, value):
    from granwave.report.reproduce import _difference

    return _difference(measured, value) if isinstance(value, (int, float, np.floating)) else None


STYLE = """body{font-family:sans-serif;max-width:70em;margin:auto;padding:1em;line-height:1.4}
table{border-collapse:collapse;margin:.4em 0}td,th{border:1px solid #ccc;padding:.15em .5em;text-align:left}
.verdict{padding:.1em .5em;border-radius:.3em;color:#fff;font-size:.8em;text-shadow:0 0 2px #000}
section{border-top:1px solid #ddd;margin-top:1em}.place{color:#666}pre{background:#f6f6f6;padding:.5em;
overflow-x:auto;font-size:.8em}img{max-width:100%}.quote{font-style:italic}"""


def write_html(rows, out: Path, figures: list[Path] | None = None, parameter_sets: dict | None = None,
               notes: list[str] | None = None) -> Path:
    """OUT/reproduce.html, one self-contained page (see the module docstring)."""
    from granwave.files import atomic_write
    from granwave.report.reproduce import verdict_counts

    figures = [Path(f) for f in figures or [] if Path(f).suffix == ".png"]
    figures_of: dict[str, list[str]] = {}
    for f in figures:
        for r in rows:
            family = r.id.split(".")[0]
            if f.stem.startswith(family) and f.stem not in figures_of.setdefault(family, []):
                figures_of[family].append(f.stem)
    counts = ", ".join(f"{n} {v}" for v, n in verdict_counts(rows).items() if n)
    html = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
            "<title>granwave reproduces the report</title>", f"<style>{STYLE}</style></head><body>",
            "<h1>granwave reproduces the report</h1>", f"<p>{escape(counts)} of {len(rows)} figures.</p>",
            f'<img alt="verdicts by pillar" src="{_png(summary_chart(rows))}">']
    html += [f"<p>{escape(n)}</p>" for n in notes or []]
    if parameter_sets:
        keys = list(next(iter(parameter_sets.values())))
        html.append(_table(["parameter set", *keys], [[escape(k), *(escape(str(v)) for v in ps.values())]
                                                     for k, ps in parameter_sets.items()]))
    html.append("<h2>Figures of the report</h2>")
    html += [_row(r, figures_of) for r in rows]
    if figures:
        html.append("<h2>Drawn by granwave</h2>")
        html += [f'<figure id="fig-{escape(f.stem)}"><img alt="{escape(f.stem)}" src="{_file_png(f)}">'
                 f"<figcaption>{escape(f.stem)}</figcaption></figure>" for f in figures]
    html.append("</body></html>")
    path = Path(out) / "reproduce.html"
    atomic_write(path, lambda p: p.write_text("\n".join(html), encoding="utf-8"))
    return path
