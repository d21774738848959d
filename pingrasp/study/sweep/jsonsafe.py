"""Values as strict JSON: what the sweep's row files, hashes and summaries are written with."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np


def json_default(o):
    """``json.dumps(default=...)``: numpy arrays and scalars as Python values, paths as text."""
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer, np.bool_)):
        return o.item()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def json_safe(value):
    """JSON-safe: NaN/inf become None (strict JSON), numpy scalars become Python ones."""
    if isinstance(value, dict):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    if isinstance(value, np.ndarray):
        return json_safe(value.tolist())
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


__all__ = ["json_default", "json_safe"]
