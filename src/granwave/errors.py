"""granwave's refusals: one base class whose message names the field and the fix.

Library layers raise them with the field in their own terms (``dt``, ``pulse 0 duration``); the scenario
layer maps fields to the TOML names a user wrote.  They subclass ValueError, so code that caught
ValueError before still does.
"""

from __future__ import annotations


class GranwaveError(ValueError):
    """Bad input or an impossible run: ``str(exc)`` is one line for the user, ``field`` what it is about."""

    def __init__(self, message: str, field: str | None = None):
        super().__init__(message)
        self.field = field
