"""Data flows one way: assembly -> simulation -> result -> analysis -> report."""

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).parents[1] / "src" / "granwave"


def imports_of(package: str) -> set[str]:
    found = set()
    for f in (SRC / package).rglob("*.py"):
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module:
                found.add(node.module)
            elif isinstance(node, ast.Import):
                found.update(a.name for a in node.names)
    return found


@pytest.mark.parametrize("package, forbidden", [
    ("assembly", ("granwave.dem", "granwave.analysis", "granwave.report", "granwave.photoelastic")),
    ("dem", ("granwave.analysis", "granwave.report")),
    ("analysis", ("granwave.report",)),
    ("photoelastic", ("granwave.report",)),
    ("continuum", ("granwave.report",)),
    ("transfer", ("granwave.report",)),
])
def test_generic_layers_do_not_import_the_layers_above(package, forbidden):
    bad = sorted(m for m in imports_of(package) if m.startswith(forbidden))
    assert not bad, f"granwave.{package} imports {bad}"
