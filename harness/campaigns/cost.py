"""The tuning cost: one scalar per candidate controller, from co-simulated metrics."""
from __future__ import annotations

import math

#: Weights of the tuning cost J = A + W_SPIKE * spike + W_SETTLE * settling (arcsec, arcsec, s).
W_SPIKE = 0.5
W_SETTLE = 100.0
#: Settling time [s] charged when the step response never settles.
UNSETTLED_S = 1.0


def tuning_cost(iso_a_arcsec: float, spike_arcsec: float, settling_time_s: float) -> float:
    """J = A + W_SPIKE spike + W_SETTLE settling [arcsec-equivalent]; an unsettled step counts UNSETTLED_S."""
    settle = settling_time_s if math.isfinite(settling_time_s) else UNSETTLED_S
    return iso_a_arcsec + W_SPIKE * spike_arcsec + W_SETTLE * settle


def cost_weights() -> dict:
    """The cost's weights, for reports (JSON keys ``A``, ``spike``, ``settling_s``)."""
    return {"A": 1.0, "spike": W_SPIKE, "settling_s": W_SETTLE}
