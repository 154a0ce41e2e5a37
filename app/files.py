"""Small output helpers shared by the CLI, the analysis, the API and the workers."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

__all__ = ["json_safe", "atomic_write", "temporary_name", "csv_cell"]


def json_safe(x):
    """JSON-ready: NaN and infinities become None, NumPy scalars and arrays Python values."""
    if isinstance(x, dict):
        return {k: json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [json_safe(v) for v in x]
    if isinstance(x, np.ndarray):
        return json_safe(x.tolist())
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, np.bool_):
        return bool(x)
    if isinstance(x, np.integer):
        return int(x)
    return x


def temporary_name(path: Path) -> Path:
    """Where `path` is written before it is renamed into place."""
    return path.with_name(f".{path.name}.tmp")


def atomic_write(path: Path, data: bytes | str) -> None:
    """Write to a temporary name, then rename: a reader never sees a half-written file."""
    tmp = temporary_name(path)
    if isinstance(data, str):
        tmp.write_text(data, encoding="utf-8")
    else:
        tmp.write_bytes(data)
    tmp.replace(path)


def csv_cell(v):
    """A value for a CSV cell: a string that a spreadsheet would read as a formula (starting with
    = + − @, a tab or a carriage return) is prefixed with an apostrophe; anything else as it is."""
    if isinstance(v, str) and v[:1] in ("=", "+", "-", "@", "\t", "\r"):
        return "'" + v
    return v
