"""The package's copy of the report's reference figures is the shared list, byte for byte (where it is at hand)."""

from importlib import resources
from pathlib import Path

import pytest

SHARED = Path(__file__).resolve().parents[2] / ".." / "shared" / "reference" / "report_values.toml"


@pytest.mark.skipif(not SHARED.is_file(), reason="the shared reference list is not beside this checkout")
def test_the_shipped_reference_list_is_the_shared_one():
    shipped = resources.files("granwave") / "data" / "report_values.toml"
    assert shipped.read_bytes() == SHARED.read_bytes()
