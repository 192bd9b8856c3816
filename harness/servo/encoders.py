"""Quantised position measurement of the motor and table encoders."""
from __future__ import annotations

from double_worm_drive.controller import quantize as _quantize

#: Default resolutions [counts per revolution]: a 20-bit motor encoder and a 26-bit table angle encoder.
MOTOR_COUNTS = 2 ** 20
TABLE_COUNTS = 2 ** 26


def quantize(angle: float, counts_per_rev: int) -> float:
    """The angle [rad] an encoder with ``counts_per_rev`` reports: the nearest whole count.

    An incremental encoder counts edges, i.e. floor(angle / increment); the
    interpolation electronics of modern encoders centre the count, so the
    reading is the nearest count, with error within +-increment/2.  The
    arithmetic is the controllers' own (``double_worm_drive.controller.quantize``).
    """
    if counts_per_rev <= 0:
        raise ValueError(f"encoder resolution {counts_per_rev!r} must be a positive count")
    return _quantize(angle, counts_per_rev)
