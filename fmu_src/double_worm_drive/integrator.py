"""Fixed-step classical RK4 with the friction return mapping, its step rule and the divergence guards.

Integer sub-step time: a communication step is split into ``n`` equal
internal steps (:func:`substeps`); the friction elements' slip positions are
corrected after every accepted step (:func:`.equations.update_slip`).  Pure
standard library; the C kernel implements :func:`advance` with the same
operation order.
"""
from __future__ import annotations

import math

from .equations import derivatives, energy, input_work, update_slip
from .parameters import value_text

#: RK4 step rule constant: h <= STEP_RULE_FACTOR / omega_max.  At h omega = 0.2 the
#: classical RK4 relative frequency error (h omega)^4 / 120 is 1.3e-5 and the amplitude
#: error (h omega)^6 / 144 is 4.4e-7 per step for the stiffest mode (docs/model.md).
STEP_RULE_FACTOR = 0.2
#: Internal steps are 1 ms divided by a whole number, so common communication steps are multiples.
STEP_RULE_BASE = 1e-3
#: A state component beyond this magnitude is treated as divergence.
DIVERGENCE_BOUND = 1e8
#: Stability limit of classical RK4 on the imaginary axis, |h omega| <= 2 sqrt(2).
RK4_STABILITY_LIMIT = 2.0 * math.sqrt(2.0)
#: Energy balance of a communication step (energy-consistent meshes only): the energy may exceed its
#: start value plus the inputs' work by at most this fraction of the step's energy scale.  Friction
#: and damping only dissipate, so a stable step shows no excess beyond the integration error at
#: contact impacts (at most 2.6e-4 of the scale measured, docs/model.md "Integrator"); beyond RK4's
#: stability limit the unstable mode's energy grows a thousandfold per step and passes any margin.
PASSIVITY_TOLERANCE = 1e-2
#: Smallest energy scale [J] of that balance: near rest the energies are micro-joules.
PASSIVITY_FLOOR = 1e-6
#: Most internal steps one communication step may take.  The compiled kernel takes about 0.3 us per internal
#: step of the default drive, so this bounds one fmi2DoStep to a few seconds; a larger step is refused
#: rather than left to hang the host (docs/using-the-fmu.md "Limits of work per call").
MAX_SUBSTEPS = 10_000_000
#: Most internal steps per second of simulated time, 1 / h, that a parameter set may need: 100 times the
#: default drive's 93 000.  A parameter set beyond it is refused at initialization (a stiffness or an
#: inertia far outside a machine tool's, or a tiny solver.internalStep).
MAX_STEP_RATE = 1e7


class DivergenceError(RuntimeError):
    """The state became non-finite or unbounded, or gained energy no input supplied, during integration."""


def divergence_message(hh: float, omega_max: float, unbalanced: bool = False) -> str:
    """The message of a :class:`DivergenceError` at internal step ``hh`` [s] (the C FMU logs it word for word)."""
    cause = (": the energy rose above its start value plus the work of the inputs" if unbalanced else "")
    return (f"state diverged within the step{cause} (internal step {hh:.3e} s; the stability limit of RK4 "
            f"is about 2.8/omega_max = {stable_step_limit(omega_max):.3e} s); reduce solver.internalStep "
            "or set it to 0 for the automatic rule")


def energy_gained(k, x0, slip0, x1, slip1, inputs) -> bool:
    """True if the energy at (x1, slip1) exceeds that at (x0, slip0) plus the inputs' work, beyond the tolerance.

    With the inputs held, the work is exact (:func:`.equations.input_work`)
    and every other element is conservative or dissipative, so
    E1 - E0 - W <= 0 up to the integration error.  The energy scale is the
    largest of |E0|, |E1|, |W| and :data:`PASSIVITY_FLOOR` [J].
    """
    e0, e1 = energy(k, x0, slip0), energy(k, x1, slip1)
    w = input_work(k, x0, x1, inputs)
    scale = max(abs(e0), abs(e1), abs(w), PASSIVITY_FLOOR)
    return not e1 - e0 - w <= PASSIVITY_TOLERANCE * scale


def automatic_step(omega_max: float) -> float:
    """Internal step [s] of the automatic rule: 1 ms / ceil(1 ms omega_max / STEP_RULE_FACTOR)."""
    h_raw = STEP_RULE_FACTOR / omega_max
    return STEP_RULE_BASE / math.ceil(STEP_RULE_BASE / h_raw)


def stable_step_limit(omega_max: float) -> float:
    """Largest internal step [s] inside RK4's stability limit for the stiffest mode, 2 sqrt(2) / omega_max."""
    return RK4_STABILITY_LIMIT / omega_max


def rk4_step(f, x, h):
    """One classical RK4 step of length ``h`` [s] of ``dx/dt = f(x)``; returns the new state."""
    k1 = f(x)
    k2 = f([xi + 0.5 * h * ki for xi, ki in zip(x, k1)])
    k3 = f([xi + 0.5 * h * ki for xi, ki in zip(x, k2)])
    k4 = f([xi + h * ki for xi, ki in zip(x, k3)])
    h6 = h / 6.0
    return [xi + h6 * (a + 2.0 * b + 2.0 * c + d) for xi, a, b, c, d in zip(x, k1, k2, k3, k4)]


def substeps(h: float, step: float) -> tuple[int, float]:
    """Number and length [s] of internal steps for a communication step ``step`` [s].

    A step that is a whole multiple of the internal step ``h`` uses ``h``
    itself, so results do not depend on the communication step.
    """
    if not (step > 0.0 and math.isfinite(step)):
        raise ValueError(f"communication step size {value_text(step)} must be positive and finite")
    if not step / h <= MAX_SUBSTEPS:  # also an infinite quotient: round() would raise OverflowError
        raise ValueError(too_many_substeps_message(h, step))
    n = round(step / h)
    if n >= 1 and abs(n * h - step) <= 1e-9 * step:
        return n, h
    n = math.ceil(step / h)
    if n > MAX_SUBSTEPS:
        raise ValueError(too_many_substeps_message(h, step))
    return n, step / n


def too_many_substeps_message(h: float, step: float) -> str:
    """Why a communication step ``step`` [s] is refused at internal step ``h`` [s] (the C FMU logs it word for word)."""
    return (f"communication step size {value_text(step)} s needs more than MAX_SUBSTEPS = {MAX_SUBSTEPS} "
            f"internal steps of {value_text(h)} s, the most one step may take; split it into steps of at most "
            f"{value_text(MAX_SUBSTEPS * h)} s")


def check_modes(omega_max: float) -> None:
    """Refuse a highest natural frequency ``omega_max`` [rad/s] that is not finite and positive (``ValueError``).

    An inertia or a stiffness at the limits of the floating-point range
    overflows the modes, and no step rule follows from them.
    """
    if not (math.isfinite(omega_max) and omega_max > 0.0):
        raise ValueError(f"the highest natural frequency omega_max = {value_text(omega_max)} rad/s of these "
                         "parameters is not finite and positive; check the stiffnesses and inertias")


def check_step_rate(h: float, omega_max: float) -> None:
    """Refuse an internal step ``h`` [s] that needs more than :data:`MAX_STEP_RATE` steps per simulated second."""
    if not 1.0 / h <= MAX_STEP_RATE:
        raise ValueError(f"the internal step {value_text(h)} s needs {value_text(1.0 / h)} internal steps per "
                         f"simulated second, more than MAX_STEP_RATE = {value_text(MAX_STEP_RATE)} (omega_max = "
                         f"{value_text(omega_max)} rad/s); lower the stiffest mode (stiffnesses, inertias) or raise "
                         "solver.internalStep")


def check_start_energy(energy_reference: float) -> None:
    """Refuse a start state whose energy [J] is not finite (``ValueError``)."""
    if not math.isfinite(energy_reference):
        raise ValueError(f"the energy of the start state {value_text(energy_reference)} J is not finite; check the "
                         "stiffnesses, inertias and the preload")
def step_once(k, x, slip, inputs, h):
    """One internal step: RK4 with the slip positions held, then the return mapping; returns (x, slip)."""
    x = rk4_step(lambda s: derivatives(k, s, slip, inputs), x, h)
    return x, update_slip(k, x, slip)


def advance(k, x, slip, inputs, h, step, omega_max):
    """Integrate over one communication step ``step`` [s] with the inputs held; returns (x, slip).

    Raises ``DivergenceError`` if the state becomes non-finite or exceeds
    :data:`DIVERGENCE_BOUND`, or, with energy-consistent meshes, if the
    drive gains energy that the inputs did not supply (:func:`energy_gained`:
    friction keeps a diverging state bounded, not its energy).  The
    arguments are never changed, so the caller keeps the state before the step.
    """
    n, hh = substeps(h, step)
    x0, slip0 = x, slip
    try:
        for _ in range(n):
            x, slip = step_once(k, x, slip, inputs, hh)
        bad = next((i for i, v in enumerate(x) if not abs(v) <= DIVERGENCE_BOUND), None)
        unbalanced = bad is None and k.energy_consistent and energy_gained(k, x0, slip0, x, slip, inputs)
    except (OverflowError, ValueError, ZeroDivisionError):
        bad, unbalanced = -1, False
    if bad is not None or unbalanced:
        raise DivergenceError(divergence_message(hh, omega_max, unbalanced))
    return x, slip
