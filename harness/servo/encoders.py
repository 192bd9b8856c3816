"""Quantised position measurement of the motor and table encoders."""
from __future__ import annotations

import math

#: Default resolutions [counts per revolution]: a 20-bit motor encoder and a 26-bit table angle encoder.
MOTOR_COUNTS = 2 ** 20
TABLE_COUNTS = 2 ** 26


def quantize(angle: float, counts_per_rev: int) -> float:
    """The angle [rad] an encoder with ``counts_per_rev`` reports: the nearest whole count.

    An incremental encoder counts edges, i.e. floor(angle / increment); the
    interpolation electronics of modern encoders centre the count, so the
    reading is the nearest count, with error within +-increment/2.
    """
    if counts_per_rev <= 0:
        raise ValueError(f"encoder resolution {counts_per_rev!r} must be a positive count")
    inc = 2.0 * math.pi / counts_per_rev
    return inc * math.floor(angle / inc + 0.5)


def motor_angle(outputs, total_ratio: float, motor_counts: int = MOTOR_COUNTS, motors: int = 1) -> float:
    """Motor encoder reading referred to the table [rad]: motor A, or the mean of A and B (``motors=2``).

    A two-motor drive is measured by the mean of its two motor encoders: each
    chain's wind-up under a bias or preload is equal and opposite, so the mean
    follows the table while either motor alone is offset by its chain's wind-up.
    """
    a = quantize(outputs["motorA.angle"], motor_counts)
    if motors == 2:
        a = 0.5 * (a + quantize(outputs["motorB.angle"], motor_counts))
    return a / total_ratio


def feedback_angle(outputs, loop: str, total_ratio: float, motor_counts: int = MOTOR_COUNTS,
                   table_counts: int = TABLE_COUNTS, motors: int = 1) -> float:
    """Measured table angle [rad] for a ``"semi"``- or ``"full"``-closed loop.

    Semi-closed: the motor encoder(s) divided by the total ratio (motor angle
    per table angle), see :func:`motor_angle`.  Fully closed: the table's own
    angle encoder.
    """
    if loop == "semi":
        return motor_angle(outputs, total_ratio, motor_counts, motors)
    if loop == "full":
        return quantize(outputs["table.angle"], table_counts)
    raise ValueError(f"loop must be 'semi' or 'full', not {loop!r}")
