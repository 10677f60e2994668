"""Data flows one way: assembly -> dem (engine) -> results -> analysis -> report.

Every package and top-level module under src/granwave ("unit") has the list of units it may import.  No
generic unit imports ``granwave.report`` or ``granwave.cli``; geometry (``assembly``) knows no engine; the
units that read results (``analysis``, ``results``, ``photoelastic``, ``transfer``, ``continuum``, ``porous``)
import the engine (``granwave.dem``) at module level only where the module's job is to run it.
"""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

SRC = Path(__file__).parents[1] / "src" / "granwave"
UNITS = sorted(p.stem if p.is_file() else p.name for p in SRC.iterdir()
               if (p.suffix == ".py" and p.stem != "__init__") or (p / "__init__.py").is_file())

BASE = {"errors", "units", "materials", "files"}
MAY_IMPORT = {
    "errors": set(),
    "files": {"errors"},                                          # its refusals are GranwaveErrors
    "units": {"errors"},
    "materials": {"errors"},
    "assembly": BASE,                                            # geometry: no engine
    # what the engine wrote, readable without it; dem: dem.loads only, the pulses a result carries (plain data:
    # dem's names load lazily, so no numba, as test_reading_results_and_lab_data_loads_no_numba checks)
    "results": BASE | {"assembly", "dem"},
    "dem": BASE | {"assembly", "results"},
    "analysis": BASE | {"assembly", "results"},
    "continuum": BASE,
    "photoelastic": BASE | {"analysis", "assembly", "results", "io"},
    "porous": BASE | {"analysis", "photoelastic", "io", "elastodynamics"},     # its plates: the FE package's parts
    "transfer": BASE | {"analysis", "assembly", "results", "io", "dem"},      # dem: transfer.calibration only
    "rock": BASE | {"analysis", "assembly", "results", "photoelastic", "io", "dem"},   # dem: rock.marble only
    "io": BASE | {"assembly", "results", "dem"},                 # scenarios build simulations; LAMMPS decks
    "pipeline": BASE | {"assembly", "results", "dem", "io", "analysis"},
    "sweep": BASE | {"assembly", "results", "io", "analysis", "pipeline"},
    "bench": BASE | {"dem", "io"},                               # times the engine beside LAMMPS
    # calibrates the DEM on photographs: runs the engine (inside functions) and inverts frames
    "sequence": BASE | {"assembly", "dem", "photoelastic"},
    "elastodynamics": BASE | {"photoelastic"},                   # finite elements; photoelastic: optics, frames
}
TOP = {"report", "cli"}
MAY_IMPORT["report"] = set(UNITS) - {"report", "cli"}
MAY_IMPORT["cli"] = set(UNITS) - {"cli"}

# known breaks, each with its reason; strict: the test fails once one is fixed, so the entry must go
KNOWN: dict[tuple[str, str], str] = {}

# modules whose job is to run the engine, so they import it at module level
RUN_THE_ENGINE = {
    "transfer/calibration.py": "Paper D's virtual calibration runs its models in the DEM",
}
READERS = ("analysis", "results", "photoelastic", "transfer", "continuum", "porous", "assembly")


def _files(unit: str) -> list[Path]:
    return [SRC / f"{unit}.py"] if (SRC / f"{unit}.py").is_file() else sorted((SRC / unit).rglob("*.py"))


def _granwave_unit(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if parts[0] == "granwave" and len(parts) > 1 else None


def _type_only(node: ast.AST) -> bool:
    return isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test)


def _imports(tree: ast.AST) -> list[str]:
    """Every import that can run (inside functions too); ``if TYPE_CHECKING:`` blocks only name types."""
    out = []
    for node in ast.iter_child_nodes(tree):
        if isinstance(node, ast.ImportFrom) and node.module:
            out.append(node.module)
            if node.module == "granwave":
                out += [f"granwave.{a.name}" for a in node.names]
        elif isinstance(node, ast.Import):
            out += [a.name for a in node.names]
        elif _type_only(node):
            out += [m for stmt in node.orelse for m in _imports(stmt)]
        else:
            out += _imports(node)
    return out


def _module_level(tree: ast.Module) -> list[str]:
    """Imports that run when the module is imported: top-level statements and their blocks, not functions."""
    return [m for node in tree.body if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))
            for m in _imports(ast.Module(body=[node], type_ignores=[]))]


def imports_of(unit: str) -> dict[str, set[str]]:
    """The granwave units each file of ``unit`` imports (anywhere in the file, inside functions too)."""
    found = {}
    for f in _files(unit):
        used = {_granwave_unit(m) for m in _imports(ast.parse(f.read_text()))}
        found[str(f.relative_to(SRC))] = used - {None, unit}
    return found


def test_every_unit_has_its_rule():
    assert set(UNITS) == set(MAY_IMPORT), f"units without a rule: {sorted(set(UNITS) - set(MAY_IMPORT))}"


@pytest.mark.parametrize("unit", sorted(MAY_IMPORT))
def test_each_unit_imports_only_the_layers_below(unit, request):
    known = {dep for u, dep in KNOWN if u == unit}
    if known:
        request.applymarker(pytest.mark.xfail(strict=True, reason="; ".join(KNOWN[(unit, d)] for d in known)))
    bad = sorted(f"{f} imports granwave.{dep}" for f, deps in imports_of(unit).items()
                 for dep in deps - MAY_IMPORT[unit])
    assert not bad, "; ".join(bad)


@pytest.mark.parametrize("unit", sorted(set(MAY_IMPORT) - TOP))
def test_no_generic_unit_imports_the_report_or_the_cli(unit):
    bad = sorted(f for f, deps in imports_of(unit).items() if deps & TOP)
    assert not bad, f"{bad} import granwave.report or granwave.cli"


@pytest.mark.parametrize("unit", READERS)
def test_readers_of_results_import_the_engine_only_to_run_it(unit):
    bad = []
    for f in _files(unit):
        rel = str(f.relative_to(SRC))
        engine = [m for m in _module_level(ast.parse(f.read_text())) if _granwave_unit(m) == "dem"]
        if engine and rel not in RUN_THE_ENGINE:
            bad.append(f"{rel}: {engine}")
    assert not bad, f"import the engine at module level: {bad}"


def test_the_rule_checker_sees_a_break():
    """The checker itself: an import inside a function counts, a TYPE_CHECKING one does not, and only the
    top-level one is at module level."""
    tree = ast.parse("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from granwave.dem import X\n"
                     "def f():\n    from granwave.report import y\nfrom granwave import dem\n")
    assert {_granwave_unit(m) for m in _imports(tree)} == {"dem", "report", None}
    assert [m for m in _module_level(tree) if _granwave_unit(m)] == ["granwave.dem"]


LAB_DATA = ["granwave.results", "granwave.analysis.waves", "granwave.analysis.fringes", "granwave.analysis.fabric",
            "granwave.analysis.calibration", "granwave.analysis.figures", "granwave.rock.gauges",
            "granwave.rock.brazil", "granwave.continuum.dbt", "granwave.transfer", "granwave.sequence.frames",
            "granwave.sequence.layout"]


def test_reading_results_and_lab_data_loads_no_numba():
    """Reducing a lab gauge record or a results file must not compile or load the DEM kernels."""
    code = ("import sys\n" + "".join(f"import {m}\n" for m in LAB_DATA) +
            "print(sorted(m for m in sys.modules if m == 'numba' or m.startswith(('numba.', 'granwave.dem'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]", out.stdout
