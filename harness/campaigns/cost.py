"""The tuning cost: one scalar per candidate controller, from co-simulated metrics.

Its terms and weights are the experiments' (:data:`harness.experiments.registry.COST_TERMS`):
J = A + W_SPIKE * spike + W_SETTLE * settling (arcsec, arcsec, s).
"""
from __future__ import annotations

import math

from harness.experiments.registry import COST_TERMS

_WEIGHTS = {term.name: term.weight for term in COST_TERMS}
#: Weight of the largest reversal spike [1] and of the step's settling time [arcsec/s].
W_SPIKE = _WEIGHTS["spike"]
W_SETTLE = _WEIGHTS["settling_s"]
#: Settling time [s] charged when the step response never settles.
UNSETTLED_S = 1.0


def tuning_cost(iso_a_arcsec: float, spike_arcsec: float, settling_time_s: float) -> float:
    """J = A + W_SPIKE spike + W_SETTLE settling [arcsec-equivalent]; an unsettled step counts UNSETTLED_S."""
    settle = settling_time_s if math.isfinite(settling_time_s) else UNSETTLED_S
    return _WEIGHTS["A"] * iso_a_arcsec + W_SPIKE * spike_arcsec + W_SETTLE * settle


def cost_weights() -> dict:
    """The cost's weights, for reports (JSON keys ``A``, ``spike``, ``settling_s``)."""
    return dict(_WEIGHTS)
