"""Strict JSON values: what ``json.dumps(..., allow_nan=False)`` accepts.

NaN and infinities become None (JSON null), numpy scalars and arrays plain
Python, paths strings.  Used by every JSON file the harness writes.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np


def strict(value):
    """``value`` with NaN and infinities as None and numpy scalars and arrays as plain Python."""
    if isinstance(value, dict):
        return {str(k): strict(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [strict(v) for v in value]
    if isinstance(value, np.ndarray):
        return strict(value.tolist())
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, Path):
        return str(value)
    return value
