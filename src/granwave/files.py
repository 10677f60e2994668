"""Writing files so that a crash never leaves a half-written one under its final name."""

import os
from pathlib import Path


def atomic_write(path: Path, writer):
    """``writer(tmp)`` writes a temporary file beside ``path`` (same suffix), then it is renamed onto ``path``,
    so no half-written file ever carries the final name."""
    path = Path(path)
    tmp = path.with_name(f".{path.stem}.tmp{path.suffix}")
    try:
        writer(tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
