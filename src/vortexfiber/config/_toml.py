"""A small TOML value writer for the value types that scenarios use.

Python's ``tomllib`` reads TOML but does not write it; the scenario files need only strings,
booleans, integers, floats and (nested) arrays of those, so a few lines do the job without a
dependency. Every float is written with ``repr``, the shortest string that reads back to the same
binary value, so ``tomllib.loads(format_value(x))`` returns exactly ``x`` (TOML 1.0, sec. "Float").
"""

from __future__ import annotations

import math
import numbers
import re
from collections.abc import Sequence

__all__ = ["format_key", "format_string", "format_value"]

_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")

# TOML basic strings: backslash and quote must be escaped, and so must every control character
# (U+0000-U+001F and U+007F); the short escapes are used where TOML has them.
_SHORT_ESCAPES = {
    "\b": "\\b",
    "\t": "\\t",
    "\n": "\\n",
    "\f": "\\f",
    "\r": "\\r",
    '"': '\\"',
    "\\": "\\\\",
}


def format_string(text: str) -> str:
    """Return ``text`` as a TOML basic string (double quotes, escaped)."""
    out = []
    for ch in text:
        if ch in _SHORT_ESCAPES:
            out.append(_SHORT_ESCAPES[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04X}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def format_key(key: str) -> str:
    """Return ``key`` as a bare key where TOML allows one, else as a quoted key."""
    return key if _BARE_KEY.match(key) else format_string(key)


def _format_float(x: float) -> str:
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    text = repr(float(x))
    # repr gives "1e-05" or "1e+16" (valid TOML) but also "5.0"; both read back exactly.
    return text


def format_value(value: object) -> str:
    """Return the TOML text of a scalar or (nested) array value.

    Parameters
    ----------
    value : bool | int | float | str | sequence of those
        Tuples and lists become TOML arrays. ``None`` has no TOML form and raises.

    Raises
    ------
    TypeError
        For a value that TOML cannot hold (``None``, mappings, other objects).
    """
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        return _format_float(float(value))
    if isinstance(value, str):
        return format_string(value)
    if isinstance(value, Sequence):
        return "[" + ", ".join(format_value(v) for v in value) + "]"
    raise TypeError(f"no TOML form for {type(value).__name__} value {value!r}")
