"""Stick-slip friction without creep: an elasto-plastic (Jenkins) element.

The friction force is a stiff pre-sliding spring ``k`` with damper ``c`` in
series with a slip element that yields at the friction limit ``F_lim``::

    e      = x - x_slip                     elastic (pre-sliding) strain [m or rad]
    F      = clip(k e + c v, -F_lim, F_lim)  friction force on the contact [N or N.m]
    F_lim  = S g(v),  g(v) = mu_c + (mu_s - mu_c) exp(-(v / v_s)^2)   (Stribeck)

``S`` is the normal force for the worm mesh (``g`` a friction coefficient)
or 1 for the table bearing (``g`` a torque).  The slip position
``x_slip`` is not an ODE state: after every accepted integration step the
return mapping :func:`return_map` moves it so that ``|k e| <= F_lim``
(elastic predictor, plastic corrector, as in rate-independent plasticity).

Why this and not tanh or LuGre:

* under a steady load below the limit the element is a linear spring, so the
  equilibrium is exact and nothing creeps (tanh regularisation creeps at a
  rate set by the load);
* in steady sliding the force is exactly ``F_lim``; there is no stiff
  bristle ODE (LuGre's bristle relaxes with rate sigma_0 |v| / g, about
  1e6 1/s at worm sliding speeds, far beyond a fixed-step explicit method);
* it is passive: ``F v >= dE_spring/dt`` in every branch (see docs/model.md).
"""
from __future__ import annotations

import math


def stribeck_limit(v: float, normal: float, coulomb: float, static: float, v_stribeck: float) -> float:
    """Friction limit ``S g(v)`` [N or N.m] at sliding velocity ``v``."""
    r = v / v_stribeck
    return normal * (coulomb + (static - coulomb) * math.exp(-r * r))


def friction_force(strain: float, v: float, k: float, c: float, limit: float) -> float:
    """Force of the element: spring-damper in stick, clipped to ``+-limit``."""
    f = k * strain + c * v
    if f > limit:
        return limit
    if f < -limit:
        return -limit
    return f


def return_map(strain: float, k: float, limit: float) -> float:
    """Elastic strain after plastic correction: ``|k strain| <= limit``."""
    if k * strain > limit:
        return limit / k
    if k * strain < -limit:
        return -limit / k
    return strain
