"""`granwave reproduce`: every figure the report states, computed beside the measured value.

Each row has one status:

* ``computed`` -- predicted by granwave under the report's parameter set;
* ``calibration_target`` -- a parameter set was fitted to that very number;
* ``input`` -- the figure sets the scale of the experiment and cannot be predicted;
* ``not_reproduced`` -- with the reason.

``computed`` holds the report's printed set; ``variants`` maps each parameter set
to its value and ``sensitivity`` each modelling choice flipped from the report's.

Each row's ``verdict`` is one of :data:`VERDICTS`, with its ``cause``: a
disagreement names its class (the report contradicting itself, with the
computed conflict of :func:`granwave.report.consistency.data_check` as its
``evidence``; a set-up or measure the text leaves open; physics the model
lacks), a calibration target says whether the printed set meets it, and a
claim no model could fail or a sum of the report's own numbers says so.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import time
import tomllib
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field
from importlib import resources
from pathlib import Path
from typing import Callable

import numpy as np

from granwave.report.families import GRANULAR_PREFIXES

STATUSES = ("computed", "calibration_target", "input", "not_reproduced")
DISAGREES = ("report inconsistent", "set-up", "measure", "physics missing", "unexplained")
VERDICTS = ("agrees", *(f"disagrees: {c}" for c in DISAGREES), "calibration target: met",
            "calibration target: missed", "holds by construction", "arithmetic", "input", "not reproduced")
AGREE_WITHIN = 0.10     # a computed number agrees within 10 % of the report's: the report's own test of its DEM


@dataclass
class Row:
    id: str
    what: str
    measured: float | bool
    computed: float | bool | None
    unit: str
    difference: float | None
    status: str
    reason: str = ""
    measure: str = ""
    measure_value: object = None
    agrees: bool | None = None
    verdict: str = ""
    cause: str = ""
    evidence: object = None
    extra: dict = field(default_factory=dict)
    variants: dict = field(default_factory=dict)
    sensitivity: dict = field(default_factory=dict)


def reference_values() -> list[dict]:
    """The shipped copy of the report's figures (report_values.toml), then the claims granwave adds."""
    out = []
    for name in ("report_values.toml", "report_claims.toml"):
        text = resources.files("granwave").joinpath(f"data/{name}").read_text()
        out += [dict(v, added_by_granwave=name == "report_claims.toml") for v in tomllib.loads(text)["value"]]
    return out


def measured_values() -> dict:
    """The report's figures by id."""
    return {v["id"]: v["measured"] for v in reference_values()}


GRANULAR = GRANULAR_PREFIXES + ("homalite.dynamic_stiffness",)


@dataclass
class Part:
    """What one family of the report computed: its rows by id, the data its figures draw, what a scoped run left
    out or added (``notes``), and the parameter sets it ran (name -> table)."""

    rows: dict[str, dict]
    figures: object = None                                  # the family's figure data; empty or None: no figures
    draw: Callable[[object, Path], list[Path]] | None = None   # draw(figures, folder) -> the files written
    parameter_sets: dict[str, dict] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)

    def write_figures(self, folder: Path) -> list[Path]:
        return self.draw(self.figures, Path(folder)) if self.figures and self.draw else []


@dataclass
class Reproduction:
    """The rows of a reproduce run and the parts that computed them (by family, in registry order)."""

    rows: list[Row]
    parts: dict[str, Part]
    timings: dict[str, tuple[float, float]] = field(default_factory=dict)   # family -> (wall s, CPU s)
    wall: float = 0.0          # s, all families (the porous plates run beside the others)

    @property
    def notes(self) -> list[str]:
        return [n for p in self.parts.values() for n in p.notes]

    @property
    def parameter_sets(self) -> dict[str, dict] | None:
        return {k: v for p in self.parts.values() for k, v in p.parameter_sets.items()} or None

    def write_figures(self, folder: Path) -> list[Path]:
        """Every part's figures drawn into ``folder``, the parts side by side on worker processes (forked, so the
        figure data need no pickling); the files, in registry order."""
        global _DRAWING
        parts = [p for p in self.parts.values() if p.figures and p.draw]
        workers = min(len(parts), os.cpu_count() or 1)
        if workers < 2 or "fork" not in multiprocessing.get_all_start_methods():
            return [f for p in parts for f in p.write_figures(folder)]
        _DRAWING = (parts, Path(folder))
        try:
            with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("fork")) as pool:
                drawn = list(pool.map(_draw_part, range(len(parts))))
        finally:
            _DRAWING = None
        return [f for files in drawn for f in files]


_DRAWING = None         # (parts, folder) for the forked figure workers


def _draw_part(k: int) -> list[Path]:
    parts, folder = _DRAWING
    return parts[k].write_figures(folder)


def asked(ids, *names) -> bool:
    """Whether ``ids`` (None: every id) holds one of ``names``: an id, or a prefix such as "hcp" or "contact"."""
    return ids is None or any(i == n or i.startswith(n + ".") for i in ids for n in names)


def _handlers(plates=None, frames: bool = False):
    """The families: name -> (the id prefixes they compute, their handler), in the order their figures appear.

    Each handler is called with the progress callback, the report's figures and the ids asked (None: every id)
    and returns a :class:`Part`.  ``plates``: the porous plates already queued (``porous.start``)."""
    from granwave.report import contact, continuum, granular, porous, rock, transfer
    return {"granular": (GRANULAR, lambda progress, reference, ids: granular.reproduce(progress, reference, ids,
                                                                                     frames=frames)),
            "transfer": (("transfer.",), lambda progress, reference, ids: transfer.reproduce(progress, ids)),
            "porous": (("porous.", "homalite.plate"),
                       lambda progress, reference, ids: porous.reproduce(progress, ids, plates)),
            "rock": (("rock.",), lambda progress, reference, ids: rock.reproduce(progress, ids)),
            "contact": (("contact.",), lambda progress, reference, ids: contact.reproduce(progress, ids)),
            "dbt": (("dbt.",), lambda progress, reference, ids: continuum.reproduce(ids))}


def _difference(measured, computed):
    """Relative difference (computed - measured) / measured; None for claims, missing values or a zero measured."""
    if isinstance(measured, bool) or computed is None or isinstance(computed, bool):
        return None
    return float((computed - measured) / measured) if measured else None


def _agrees(measured, computed, status) -> bool | None:
    """A claim agrees when it holds as the report says; a computed number within AGREE_WITHIN of the report's."""
    if status != "computed" or computed is None:
        return None
    if isinstance(measured, bool):
        return bool(computed == measured)
    d = _difference(measured, computed)
    return None if d is None else bool(abs(d) <= AGREE_WITHIN)


def verdict(status: str, agrees: bool | None, kind: str | None = None, cls: str | None = None) -> str:
    """The verdict of a row (one of :data:`VERDICTS`): ``kind`` "holds by construction" or "arithmetic" for a
    figure no model could miss; ``cls`` the class of a disagreement (one of :data:`DISAGREES`)."""
    if status == "calibration_target":
        return "calibration target: " + ("met" if agrees else "missed")
    if status != "computed" or agrees is None:
        return status.replace("_", " ")
    if kind:
        return kind
    return "agrees" if agrees else f"disagrees: {cls or 'unexplained'}"


def _decide(row_id: str, c: dict, status: str, agrees: bool | None, checks) -> tuple[str, str, object]:
    """(verdict, cause, evidence) of one computed row; ``checks()`` gives the report's conflicts with itself."""
    kind = c.get("kind")
    if kind:
        return verdict(status, agrees, kind), c.get("why", ""), None
    if status == "calibration_target" and agrees is not None:
        return verdict(status, agrees), f"the printed set {'meets' if agrees else 'misses'} it", None
    if status != "computed" or agrees is not False:
        return verdict(status, agrees), "", None
    from granwave.report.consistency import finding
    conflict = finding(row_id, checks())
    if conflict is not None:
        return verdict(status, False, cls="report inconsistent"), conflict["what"], conflict
    cls, cause = c.get("if_disagrees", ("unexplained", c.get("note_if_false", "")))
    return verdict(status, False, cls=cls), cause, None


def _select(values, only):
    if not only:
        return values
    unknown = [o for o in only if not any(v["id"] == o or v["id"].startswith(o) for v in values)]
    if unknown:
        prefixes = ", ".join(sorted({v["id"].split(".")[0] + "." for v in values}))
        raise ValueError(f"--only {unknown[0]!r}: no reference id is or starts with it; the ids start with "
                         f"{prefixes}")
    return [v for v in values if any(v["id"] == o or v["id"].startswith(o) for o in only)]


def run(only: list[str] | None = None, progress=None, frames: bool = False) -> Reproduction:
    """The rows of the ids ``only`` names (ids or prefixes; None: every id), each family computing only what
    they need, and the parts that computed them (their figure data and notes).  ``frames``: the granular
    part also runs the ``frames`` parameter set (K_n and C_n calibrated from a photograph sequence)."""
    values = _select(reference_values(), only)
    ids = {v["id"] for v in values} if only else None
    measured = measured_values()
    parts, timings = {}, {}
    begun = time.perf_counter()
    wanted = [name for name, (pre, _) in _handlers().items() if any(v["id"].startswith(pre) for v in values)]
    plates = None
    if "porous" in wanted:          # its plates run in worker processes, beside the families computed here
        from granwave.report import porous
        plates = porous.start(ids=ids)
    for name, (pre, fn) in _handlers(plates, frames).items():
        if name in wanted:
            wall, cpu = time.perf_counter(), time.process_time()
            parts[name] = fn(progress=progress, reference=measured, ids=ids)
            timings[name] = (time.perf_counter() - (begun if name == "porous" else wall), time.process_time() - cpu)
    computed = {k: row for p in parts.values() for k, row in p.rows.items()}
    found = []

    def checks():
        if not found:
            from granwave.report.consistency import data_check
            found.append(data_check())
        return found[0]
    rows = []
    for v in values:
        c = computed.get(v["id"])
        if c is None:
            rows.append(Row(v["id"], v["what"], v["measured"], None, v["unit"], None, "not_reproduced",
                            "no computation for this figure yet", verdict="not reproduced",
                            extra={"place": f"Paper {v['paper']}"}))
            continue
        val = c.get("computed")
        status = c.get("status", "computed" if val is not None else "not_reproduced")
        agrees = _agrees(v["measured"], val, "computed" if status == "calibration_target" else status)
        reason = c.get("note_if_false", "") or c.get("reason", "") if agrees is False else c.get("reason", "")
        if status == "not_reproduced" and not reason:
            reason = "no value was computed for this figure"
        extra = {k: c[k] for k in ("speeds", "same_figure_as") if k in c}
        extra["place"] = f"Paper {v['paper']}" + (f"; {v['note']}" if v.get("note") else "")
        if v["added_by_granwave"]:
            extra["source"] = v["note"]
        decided, cause, evidence = _decide(v["id"], c, status, agrees, checks)
        rows.append(Row(v["id"], v["what"], v["measured"], val, v["unit"], _difference(v["measured"], val),
                        status, reason, c.get("measure", ""), c.get("measure_value"), agrees,
                        decided, cause, evidence, extra, c.get("variants", {}), c.get("sensitivity", {})))
    return Reproduction(rows, parts, timings, time.perf_counter() - begun)


VERDICT_TEXT = {
    "disagrees: report inconsistent": "the report's own statements or numbers conflict; the conflict is computed "
                                      "(granwave.report.consistency) and quoted with its places in the text",
    "disagrees: set-up": "the text leaves open how the experiment was set up (named in the row)",
    "disagrees: measure": "the text leaves open how the figure was read (named in the row)",
    "disagrees: physics missing": "the model lacks what the figure depends on (named in the row)",
    "disagrees: unexplained": "no cause found: a candidate granwave defect",
    "calibration target: met / missed": "a parameter set was fitted to this figure; whether the printed set meets it",
    "holds by construction": "no parameter set could fail it (symmetry, or how the measure is built)",
    "arithmetic": "a sum of the report's own numbers, with no model in it",
}
UNITLESS = ("1", "bool")
STATUS_TEXT = {
    "computed": "predicted by granwave under the report's printed parameter set",
    "calibration_target": "a parameter set was fitted to this very number; the verdict says whether the report's "
                          "printed set meets it",
    "input": "the figure sets the scale of the experiment and cannot be predicted",
    "not_reproduced": "not computed, with the reason below",
}


def _fmt(x):
    if x is None:
        return "—"
    if isinstance(x, (bool, np.bool_)):
        return "true" if x else "false"
    return f"{x:.4g}"


def with_unit(x, unit: str) -> str:
    """A value and its unit as a reader writes them: no unit for a ratio ("1") or a claim ("bool")."""
    return _fmt(x) + ("" if unit in UNITLESS or x is None else f" {unit}")


def relative(d) -> str:
    return "—" if d is None else f"{d:+.1%}"


def _verdict(r: Row, value) -> str:
    """A value next to the report's: its relative difference, or agrees / disagrees for a claim."""
    if value is None:
        return "—"
    if isinstance(r.measured, bool):
        return _fmt(value) + ("" if value == r.measured else " ✗")
    d = _difference(r.measured, value)
    return f"{_fmt(value)} ({d:+.0%})" if d is not None else _fmt(value)


def summary(rows: list[Row]) -> dict[str, int]:
    """How many rows have each status, and how many computed rows are figures of their own."""
    out = {s: sum(r.status == s for r in rows) for s in STATUSES}
    out["independent computed"] = sum(r.status == "computed" and "same_figure_as" not in r.extra for r in rows)
    claims = [r for r in rows if r.status == "computed" and isinstance(r.measured, bool)]
    out["claims agree"] = sum(bool(r.agrees) for r in claims)
    out["claims disagree"] = sum(r.agrees is False for r in claims)
    return out


def verdict_counts(rows: list[Row]) -> dict[str, int]:
    """How many rows have each verdict."""
    return {v: sum(r.verdict == v for r in rows) for v in VERDICTS}


def _sentence(text: str) -> str:
    return f" {text[0].upper()}{text[1:]}." if text else ""


def write(rows: list[Row], out: Path, figures: list[Path] | None = None,
          parameter_sets: dict[str, dict] | None = None, notes: list[str] | None = None) -> dict[str, Path]:
    """reproduce.json (one object per row), reproduce.md (tables, then how each figure was decided) and
    reproduce.html (:func:`granwave.report.html.write_html`, the same as one page to read in a browser).

    ``notes``: what a run limited by ``--only`` left out or added (:attr:`Reproduction.notes`), under the header."""
    from granwave.files import atomic_write

    out.mkdir(parents=True, exist_ok=True)
    js = out / "reproduce.json"
    atomic_write(js, lambda p: p.write_text(json.dumps([asdict(r) for r in rows], indent=1, default=float)))
    md = out / "reproduce.md"
    counts = summary(rows)
    lines = ["# granwave reproduces the report", "",
             "`computed` is granwave under the report's own printed parameter set. " +
             ", ".join(f"{v} {k.replace('_', ' ')}" for k, v in counts.items()) + " (a figure that repeats "
             "another, marked 'the same figure as', is not independent).", "",
             "Verdicts: " + ", ".join(f"{v} {k}" for k, v in verdict_counts(rows).items() if v) +
             f". A computed number agrees when it lies within {AGREE_WITHIN:.0%} of the report's (the report's own "
             "test of its DEM against its experiments), a claim when it holds as the report states it. "
             "`relative difference` is (computed - measured) / measured.", ""]
    lines += [f"- `{k}`: {t}." for k, t in STATUS_TEXT.items()] + [""]
    lines += [f"- **{k}**: {t}." for k, t in VERDICT_TEXT.items()] + [""]
    if notes:
        lines += ["`--only` limited this run:", ""] + [f"- {n}" for n in notes] + [""]
    if parameter_sets:
        keys = list(next(iter(parameter_sets.values())))
        lines += ["| parameter set | " + " | ".join(keys) + " |", "|---" * (len(keys) + 1) + "|"]
        lines += [f"| {name} | " + " | ".join(_fmt(v) if isinstance(v, (int, float)) else str(v)
                                               for v in ps.values()) + " |" for name, ps in parameter_sets.items()]
        lines += ["", "SI units (N/m, N s/m, s, N).", ""]
    lines += ["| id | what | measured | computed | relative difference | verdict | status |",
              "|---|---|---|---|---|---|---|"]
    for r in rows:
        mark = f"**{r.verdict}**" if r.verdict.startswith("disagrees") else r.verdict
        lines.append(f"| `{r.id}` | {r.what} | {with_unit(r.measured, r.unit)} | {with_unit(r.computed, r.unit)} | "
                     f"{relative(r.difference)} | {mark} | {r.status} |")
    groups: dict[tuple, list[Row]] = {}
    for r in rows:
        if r.variants:
            groups.setdefault((tuple(r.variants), tuple(r.sensitivity)), []).append(r)
    for (sets, choices), varied in groups.items():
        head = list(dict.fromkeys(k for r in varied for k in r.extra.get("speeds", {})))
        speeds = bool(head)
        if choices:
            lines += ["", "## Sensitivity: each modelling choice the text leaves open", "",
                      "Every value beside the report's, with its difference (✗: the claim fails). " +
                      " and ".join(f"`{s}`" for s in sets) +
                      (" are the two parameter sets" if len(sets) > 1 else " is the parameter set") +
                      "; the other columns flip one choice of the report "
                      "set (— : that choice does not touch this experiment). For speeds, every measure stands "
                      "beside the row's: the fringe front at three charge loads (a linear model's absolute "
                      "fringe moves with the load), the half-peak force front and the peak arrival.", ""]
        else:
            lines += ["", f"## Variants of {', '.join(sorted({r.id.split('.')[0] for r in varied}))}", "",
                      "Each figure beside its variants, with its difference from the report's value; how each "
                      "variant differs is told under its figure below.", ""]
        lines += ["| id | measured | " + " | ".join(list(sets) + list(choices) + head) + " |",
                  "|---" * (2 + len(sets) + len(choices) + len(head)) + "|"]
        for r in varied:
            cells = [_verdict(r, r.variants.get(s)) for s in sets]
            cells += [_verdict(r, r.sensitivity.get(c)) for c in choices]
            if speeds:
                sp = r.extra.get("speeds", {})
                cells += [_verdict(r, sp.get(k)) for k in head]
            lines.append(f"| `{r.id}` | {_fmt(r.measured)} | " + " | ".join(cells) + " |")
    lines += ["", "## How each figure was decided", ""]
    for r in rows:
        same = f" The same figure as `{r.extra['same_figure_as']}`." if "same_figure_as" in r.extra else ""
        source = f" A claim granwave adds to the reference list: {r.extra['source']}." if "source" in r.extra else ""
        if r.status in ("computed", "calibration_target"):
            tag = " (calibration target)" if r.status == "calibration_target" else ""
            value = f"; value {r.measure_value}" if r.measure_value is not None else ""
            why = f" **{r.verdict}**: {r.cause}." if r.cause else ""
            where = f" Where: {r.evidence['where']}." if isinstance(r.evidence, dict) else ""
            lines.append(f"- `{r.id}`{tag}: {r.measure}{value}." + same + why + where + _sentence(r.reason)
                         + source)
        elif r.status == "input":
            lines.append(f"- `{r.id}`: an input — {r.reason}.")
        else:
            lines.append(f"- `{r.id}`: not reproduced — {r.reason}." + source)
    if figures:
        lines += ["", "## Figures", ""] + [f"![{p.stem}]({p.relative_to(out)})" for p in figures]
    atomic_write(md, lambda p: p.write_text("\n".join(lines) + "\n"))
    from granwave.report.html import write_html
    return {"json": js, "report": md, "html": write_html(rows, out, figures, parameter_sets, notes)}
