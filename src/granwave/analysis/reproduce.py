"""`granwave reproduce`: every figure the report states, computed beside the measured value."""

from __future__ import annotations

import json
import tomllib
from dataclasses import asdict, dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np


@dataclass
class Row:
    id: str
    what: str
    measured: float | bool
    computed: float | bool | None
    unit: str
    difference: float | None
    status: str                      # "computed" or "not_reproduced"
    reason: str = ""
    measure: str = ""
    measure_value: object = None
    agrees: bool | None = None
    extra: dict = field(default_factory=dict)


def reference_values() -> list[dict]:
    """The shipped copy of the report's figures (report_values.toml)."""
    text = resources.files("granwave").joinpath("data/report_values.toml").read_text()
    return tomllib.loads(text)["value"]


# (id prefix, function computing that pillar's figures)
GRANULAR = ("chain.", "geom1b.", "bcc.", "hcp.", "hhcp.", "branch.", "voids.", "inclusion.",
            "homalite.dynamic_stiffness")


def _handlers():
    from granwave.analysis import granular
    from granwave.continuum import paper_a
    return [(("dbt.",), paper_a.reproduce), (GRANULAR, granular.reproduce)]


PENDING = {
    "porous.": "porous plates (Paper G) are not in granwave yet",
    "contact.": "the dynamic contact of large bodies (Paper H) is not in granwave yet",
    "rock.": "rock media (Paper I) are not in granwave yet",
    "transfer.": "load transfer coefficients (Paper D) are not in granwave yet",
    "homalite.plate": "plate wave speeds belong to the porous-plate pillar (Paper G), not in granwave yet",
}


def _difference(measured, computed):
    if isinstance(measured, bool) or computed is None:
        return None
    return float((computed - measured) / measured) if measured else None


def run(only: list[str] | None = None, progress=None) -> list[Row]:
    values = reference_values()
    if only:
        unknown = [o for o in only if not any(v["id"] == o or v["id"].startswith(o) for v in values)]
        if unknown:
            raise ValueError(f"--only {unknown[0]!r}: no reference id is or starts with it")
        values = [v for v in values if any(v["id"] == o or v["id"].startswith(o) for o in only)]
    computed: dict[str, dict] = {}
    handlers = [(pre, fn) for pre, fn in _handlers() if any(v["id"].startswith(pre) for v in values)]
    extras = {}
    for k, (_, fn) in enumerate(handlers):
        got = fn(progress=progress) if fn.__code__.co_varnames[:1] == ("progress",) else fn()
        extras.update({key: got.pop(key) for key in [x for x in got if x.startswith("_")]})
        computed.update(got)
        if progress:
            progress(k + 1, len(handlers))
    run.extras = extras     # what the figures need (calibration, branch grid), kept beside the rows
    rows = []
    for v in values:
        c = computed.get(v["id"])
        if c is not None and c.get("computed") is None:
            rows.append(Row(v["id"], v["what"], v["measured"], None, v["unit"], None, "not_reproduced", c["reason"]))
            continue
        if c is None:
            reason = next((r for p, r in PENDING.items() if v["id"].startswith(p)),
                          "no computation for this figure yet")
            rows.append(Row(v["id"], v["what"], v["measured"], None, v["unit"], None, "not_reproduced", reason))
            continue
        val = c["computed"]
        agrees = (val == v["measured"]) if isinstance(v["measured"], bool) else None
        reason = c.get("note_if_false", "") if agrees is False else c.get("reason", "")
        rows.append(Row(v["id"], v["what"], v["measured"], val, v["unit"], _difference(v["measured"], val),
                        "computed", reason, c.get("measure", ""), c.get("measure_value"), agrees))
    return rows


def _fmt(x):
    if x is None:
        return "—"
    if isinstance(x, (bool, np.bool_)):
        return "true" if x else "false"
    return f"{x:.4g}"


def write(rows: list[Row], out: Path, figures: list[Path] | None = None) -> dict[str, Path]:
    out.mkdir(parents=True, exist_ok=True)
    js = out / "reproduce.json"
    js.write_text(json.dumps([asdict(r) for r in rows], indent=1, default=float))
    md = out / "reproduce.md"
    lines = ["# granwave reproduces the report", "",
             "| id | what | measured | computed | difference | status |", "|---|---|---|---|---|---|"]
    for r in rows:
        diff = _fmt(r.difference) if r.difference is not None else (
            "agrees" if r.agrees else ("**disagrees**" if r.agrees is False else "—"))
        lines.append(f"| `{r.id}` | {r.what} | {_fmt(r.measured)} {r.unit} | {_fmt(r.computed)} | {diff} | {r.status} |")
    lines += ["", "## How each figure was decided", ""]
    for r in rows:
        if r.status == "computed":
            lines.append(f"- `{r.id}`: {r.measure}; value {r.measure_value}." + (f" {r.reason}" if r.reason else ""))
        else:
            lines.append(f"- `{r.id}`: not reproduced — {r.reason}.")
    if figures:
        lines += ["", "## Figures", ""] + [f"![{p.stem}]({p.relative_to(out)})" for p in figures]
    md.write_text("\n".join(lines) + "\n")
    return {"json": js, "report": md}
