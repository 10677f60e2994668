"""granwave's refusals: one base class whose message names the field and the fix.

Library layers raise them with the fields in their own terms (``dt``, ``pulses[0].duration``) written
into the message as they are; the scenario layer renames them to the TOML names a user wrote
(:meth:`GranwaveError.renamed`).  They subclass ValueError, so code that caught ValueError before still
does.
"""

from __future__ import annotations

import re


class GranwaveError(ValueError):
    """Bad input or an impossible run: ``str(exc)`` is one line for the user.

    ``field`` is what it is about; ``fields`` every field name the message writes out.
    """

    def __init__(self, message: str, field: str | None = None, fields: tuple[str, ...] = ()):
        super().__init__(message)
        self.field = field
        self.fields = tuple(dict.fromkeys(((field,) if field else ()) + tuple(fields)))

    def renamed(self, rename) -> str:
        """The message with each of its fields written as ``rename(field)`` (whole names only)."""
        msg = str(self)
        for f in sorted(self.fields, key=len, reverse=True):
            msg = re.sub(rf"(?<![\w.\[]){re.escape(f)}(?![\w\[])", lambda _m, f=f: rename(f), msg)
        return msg
