"""Files in and out: every input file read by its role, and writes that a crash never leaves half done.

Input files are read through :func:`read_text`, :func:`read_csv` and :func:`check_npz`: a file that
is missing, a folder, empty, binary, not UTF-8 or truncated gets one line naming the file and the
role it was given for (``GranwaveError``), never a codec or parser traceback.
"""

from __future__ import annotations

import csv
import io
import os
import tomllib
import zipfile
from pathlib import Path

from granwave.errors import GranwaveError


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


def _read_bytes(path: Path, role: str, error) -> bytes:
    try:
        return path.read_bytes()
    except IsADirectoryError:
        raise error(f"{role} {str(path)!r} is a folder: give the {role} itself") from None
    except OSError as exc:
        raise error(f"{role} {str(path)!r} cannot be read: {exc.strerror or exc}") from None


def read_text(path: str | Path, role: str, empty_ok: bool = False, error: type[Exception] = GranwaveError) -> str:
    """The text of the input file ``path`` given as a ``role`` ("scenario", "gauge CSV"), or ``error`` in one
    line naming both: unreadable, binary (a NUL byte), not UTF-8 text, or empty (unless ``empty_ok``).
    A byte-order mark, as spreadsheets write, is dropped."""
    path = Path(path)
    data = _read_bytes(path, role, error)
    if b"\0" in data:
        raise error(f"{role} {str(path)!r} is a binary file, not text: give the {role} itself")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise error(f"{role} {str(path)!r} is not UTF-8 text (byte {exc.start} is 0x{data[exc.start]:02x}): "
                    f"save the {role} as UTF-8") from None
    if not empty_ok and not text.strip():
        raise error(f"{role} {str(path)!r} is empty: give a {role} with its content")
    return text


def read_toml(path: str | Path, role: str, error: type[Exception] = GranwaveError) -> dict:
    """A TOML file given as ``role`` as a dict, or ``error`` in one line: what :func:`read_text` refuses,
    not TOML, or holding no field at all (only comments)."""
    try:
        data = tomllib.loads(read_text(path, role, error=error))
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{role} {str(path)!r} is not valid TOML: {exc}") from None
    if not data:
        raise error(f"{role} {str(path)!r} holds no field, only comments: write its tables (see its docs/ page)")
    return data


def read_csv(path: str | Path, role: str, need: tuple[str, ...] = (), error: type[Exception] = GranwaveError,
             comments: str = "#") -> tuple[list[str], list[tuple[int, list[str]]]]:
    """The header and the rows (line number, cells) of a CSV file given as ``role``; lines starting with
    ``comments`` and blank lines are skipped.  Refused in one line: what :func:`read_text` refuses, a missing
    column of ``need``, and a row with more or fewer cells than the header (a cell beyond the header
    would otherwise be dropped in silence)."""
    text = read_text(path, role, error=error)
    lines = [(n, s) for n, s in enumerate(text.splitlines(), start=1)
             if s.strip() and not (comments and s.lstrip().startswith(comments))]
    where = f"{role} {str(path)!r}"
    if not lines:
        raise error(f"{where} holds no header line" + (f"; the first line must be {','.join(need)}" if need else ""))
    (hline, head), *body = lines
    header = [h.strip() for h in next(csv.reader(io.StringIO(head)))]
    missing = [c for c in need if c not in header]
    if missing:
        raise error(f"{where}, line {hline} (header): no column {missing[0]!r}; the header must hold "
                    f"{','.join(need)}")
    rows = []
    for n, s in body:
        cells = [c.strip() for c in next(csv.reader(io.StringIO(s)))]
        if len(cells) != len(header):
            raise error(f"{where}, line {n}: {len(cells)} values for the {len(header)} columns {','.join(header)}; "
                        "give one value per column")
        rows.append((n, cells))
    return header, rows


def check_npz(path: str | Path, role: str, error: type[Exception] = GranwaveError) -> None:
    """Refuse in one line a ``role`` file that is not a whole npz (zip) archive: missing, a folder, another
    kind of file or truncated."""
    path = Path(path)
    _read_bytes(path, role, error)
    try:
        with zipfile.ZipFile(path) as z:
            bad = z.testzip()
    except (zipfile.BadZipFile, OSError, EOFError):
        raise error(f"{role} {str(path)!r} is not a granwave {role} (not an npz archive: another kind of file, or "
                    "cut short); delete it and run again without --resume") from None
    if bad is not None:
        raise error(f"{role} {str(path)!r} is damaged ({bad} fails its check): delete it and run again "
                    "without --resume")
