"""What each config key means, read from its declaration: the comment on the field's
line in :mod:`navexp.config` (``[symbol, ]unit, meaning``). The help page and the
figures' axis labels come from here, so they cannot drift from the code."""

from __future__ import annotations

import functools
import inspect
import re

FIELD_LINE = re.compile(r"^\s+(\w+): [^=]+= (.+?)(?:\s+#\s*(.*))?$")
UNITS = ("m", "s", "m/s", "rad", "rad/s", "1/s", "1/m^2", "m^2")
"""The units a field's comment may name (its first such comma-separated token)."""


@functools.cache
def field_comments(cls: type) -> dict[str, str]:
    """Field -> the comment on its line in ``cls``'s own source (its unit and meaning)."""
    out = {}
    for line in inspect.getsource(cls).splitlines():
        match = FIELD_LINE.match(line)
        if match and match.group(3):
            out[match.group(1)] = match.group(3)
    return out


def unit_of(comment: str) -> str | None:
    """The unit a field's comment names, None if it names none (a count, a name)."""
    for token in re.split(r"[,:]\s*", comment):
        if token.strip() in UNITS:
            return token.strip()
    return None
