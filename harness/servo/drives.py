"""Named drive configurations for the experiments: plant parameters, torque law and gains.

| name | plant | torque law |
|---|---|---|
| ``double`` | drive.mode 1, mechanical preload (defaults) | :class:`SynchronizedPair` |
| ``double-ff`` | the same | :class:`SynchronizedPair` with friction feed-forward |
| ``ebias`` | drive.mode 1, preload.assemblyForce 0 | :class:`ElectricalBias`, 3 N.m |
| ``single-b0``, ``single-b5``, ``single-b20`` | drive.mode 0, half-gap 0 / 5 / 20 um | :class:`SingleMotor` |

Gains come from :func:`harness.servo.design.design` (python-control, PM >= 45 deg,
GM >= 6 dB, largest bandwidth) for the chosen loop.  Experiments run the
FMU with ``solver.internalStep = EXPERIMENT_STEP`` (docs/results.md gives the
check that this does not change the measured figures).
"""
from __future__ import annotations

import functools

from double_worm_drive.model import DriveModel

from harness.servo.defaults import CONTROL_STEP, EXPERIMENT_STEP
from harness.servo.design import design, design_cascade
from harness.servo.laws import DirectionSplit, ElectricalBias, SingleMotor, SynchronizedPair
from harness.servo.loop import LoopConfig

DRIVES = {
    "double": ({"drive.mode": 1}, "sync"),
    "double-ff": ({"drive.mode": 1}, "sync-ff"),
    "ebias": ({"drive.mode": 1, "preload.assemblyForce": 0.0}, "bias"),
    "single-b0": ({"drive.mode": 0, "mesh.backlash": 0.0}, "single"),
    "single-b5": ({"drive.mode": 0, "mesh.backlash": 5e-6}, "single"),
    "single-b20": ({"drive.mode": 0, "mesh.backlash": 20e-6}, "single"),
}
CONTROLLERS = ("pid", "cascade")
BIAS_TORQUE = 3.0  # N.m, electrical bias of the 'ebias' drive


#: Torque-distribution laws by name (``make_config(..., law=...)`` overrides the drive's own).
LAWS = ("sync", "sync-ff", "bias", "single")


def make_config(drive: str, loop: str, overrides: dict | None = None, step: float = CONTROL_STEP,
                internal_step: float = EXPERIMENT_STEP, torque_limit: float = 20.0,
                controller: str = "pid", law: str | None = None) -> LoopConfig:
    """A :class:`LoopConfig` for a named drive, loop (``"semi"`` or ``"full"``) and controller.

    ``controller``: ``"pid"`` (one position PID) or ``"cascade"`` (P position
    loop around a PI velocity loop on the motor encoder).  ``law``: a name
    from :data:`LAWS` to replace the drive's torque-distribution law.
    """
    if drive not in DRIVES:
        raise ValueError(f"unknown drive {drive!r}; choose from {', '.join(DRIVES)}")
    if controller not in CONTROLLERS:
        raise ValueError(f"unknown controller {controller!r}; choose from {', '.join(CONTROLLERS)}")
    base, law_name = DRIVES[drive]
    if law is not None:
        if law not in LAWS:
            raise ValueError(f"unknown torque law {law!r}; choose from {', '.join(LAWS)}")
        law_name = law
    plant = {**base, **(overrides or {}), "solver.internalStep": internal_step}
    model = DriveModel(plant, assemble=False)
    check_servo_plant(model)
    n = model.total_ratio
    key = tuple(sorted(plant.items()))
    gains = designed_gains(key, loop, step, "pid")
    cascade = designed_gains(key, loop, step, "cascade") if controller == "cascade" else None
    if law_name in ("sync", "sync-ff"):
        ff = None
        if law_name == "sync-ff":
            worm_force = DriveModel(plant).outputs()["wormA.force"]  # preload at assembly
            ff = DirectionSplit.for_plant(model.params, worm_force)
        law_obj = SynchronizedPair.for_plant(model.constants.J_m, n, dt=step, torque_limit=torque_limit, feed_forward=ff)
    elif law_name == "bias":
        law_obj = ElectricalBias(BIAS_TORQUE)
    else:
        law_obj = SingleMotor()
    return LoopConfig(gains=gains, law=law_obj, loop=loop, total_ratio=n, torque_limit=torque_limit,
                      step=step, plant=plant, cascade=cascade, motors=1 if law_name == "single" else 2)


def check_servo_plant(model: DriveModel) -> None:
    """Refuse the ``paper`` preset for closed-loop moves, with the reason.

    The paper's Table 2 implies an STE amplitude eps_1 = f_a l = 1538.4 x 1 um
    = 1.54 mm (presets.paper_preset): as the table turns, that displacement
    swings each gear-mesh force by about k_m eps_1 = 15 kN at the mesh
    frequency, and the self-locking worms pass it to the motors.  Measured: a
    1 rad, 1 s move of the double drive ends at 0.36 rad with the torque
    saturated, while the same radii and soft mesh with a 2 um STE track it to
    the encoder resolution (docs/results.md, "The paper preset in a servo
    loop").  The preset exists for the paper's dimensionless study.
    """
    if model.params["preset"] != "paper":
        return
    k = model.constants
    ste = max((abs(amp) for _, amp, _ in k.ste_harmonics), default=0.0)
    raise ValueError(
        f"preset 'paper' cannot run a closed-loop move: its STE amplitude {ste * 1e3:.3g} mm (the paper's "
        f"f_a = 1538 with l = 1 um) swings each gear-mesh force by k_m * eps = {k.k_m * ste:.0f} N as the table "
        "turns, so no servo positions the table; the preset is for the paper's dimensionless study "
        "(python -m harness paper). Use preset 'iso6336', or 'custom' with the paper's radii and stiffness "
        "and a micrometre STE")


#: Designs handed in by another process (a sweep's parent), keyed like :func:`_designed`.
_SEEDED: dict = {}


def designed_gains(plant_items: tuple, loop: str, step: float, controller: str):
    """Designed gains for a plant, loop, step and controller: a seeded design if present, else computed (cached)."""
    key = (plant_items, loop, step, controller)
    if key in _SEEDED:
        return _SEEDED[key]
    gains = _designed(plant_items, loop, step, controller)
    _SEEDED[key] = gains
    return gains


def known_designs() -> dict:
    """Every design this process has computed or been given (to seed worker processes)."""
    return dict(_SEEDED)


def seed_designs(designs: dict) -> None:
    """Adopt designs computed elsewhere (:func:`known_designs` of another process)."""
    _SEEDED.update(designs)


@functools.lru_cache(maxsize=64)
def _designed(plant_items: tuple, loop: str, step: float, controller: str):
    """Designed gains, cached per (plant, loop, step, controller): the cascade scan takes seconds."""
    plant = dict(plant_items)
    return (design_cascade if controller == "cascade" else design)(plant, loop, dt=step)["gains"]
