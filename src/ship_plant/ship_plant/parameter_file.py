"""What the plant's parameter files (vessel, actuators) share: reading one, checking a number.

Each file's own module names its schema and its error class; the messages name the file
and the field at fault.
"""

from __future__ import annotations

import math
from pathlib import Path

import yaml

# libyaml's parser when PyYAML has it: 1 ms for the catamaran's file against 16 ms (each node
# reads it as it starts); a file it refuses is parsed again by PyYAML's own, for its message
# (which quotes the line at fault).
_FAST_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def read_yaml(path: Path, kind: str, error: type[ValueError]) -> object:
    """The parsed YAML of path; error("<kind> file <path>: ...") if unreadable or not YAML."""
    try:
        text = path.read_text()
    except OSError as exc:
        raise error(f"{kind} file {path}: cannot read it: {exc.strerror}") from exc
    try:
        return yaml.load(text, Loader=_FAST_LOADER)
    except yaml.YAMLError:
        pass
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise error(f"{kind} file {path}: not valid YAML: {exc}") from exc


def check_value(raw: object, length: int, bound: str | None) -> str | None:
    """Why raw is not a valid value, or None if it is: a finite number (length 0) or a list of
    length numbers, each within bound (">0", ">=0", or None / "any" for none)."""
    if length and (not isinstance(raw, list) or len(raw) != length):
        return f"must be a list of {length} numbers, got {raw!r}"
    for item in raw if length else [raw]:  # type: ignore[union-attr]
        if isinstance(item, bool) or not isinstance(item, (int, float)):
            return f"must be a number, got {item!r}"
        if not math.isfinite(item):
            return f"must be finite, got {item!r}"
        if bound == ">0" and item <= 0:
            return f"must be > 0, got {item!r}"
        if bound == ">=0" and item < 0:
            return f"must be >= 0, got {item!r}"
    return None
