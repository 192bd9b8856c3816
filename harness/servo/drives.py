"""Named drive configurations for the experiments: plant parameters, torque law and gains.

| name | plant | torque law |
|---|---|---|
| ``double`` | drive.mode 1, mechanical preload (defaults) | :class:`SynchronizedPair` |
| ``double-ff`` | the same | :class:`SynchronizedPair` with friction feed-forward |
| ``ebias-b*`` | drive.mode 1, preload.assemblyForce 0 | :class:`ElectricalBias`, 3 N.m |
| ``single-b*`` | drive.mode 0 | :class:`SingleMotor` |

``double`` and ``double-ff`` run at the default gear-mesh half-gap
(``mesh.backlash``, 188 um: half the minimum backlash of ISO/TR 10064-2 for
this gear pair, docs/model.md), which their preload closes at assembly.
Every family runs as ``<name>-b0``, ``-b5`` and ``-b20`` at half-gaps of 0, 5
and 20 um (:data:`GAPS`), so that all drives can be compared at one
manufacturing gap.  The mechanical-preload drives at another gap are
assembled for the default drive's gear-mesh preload
(:func:`equal_preload_force`): the fitter tightens the nuts by the force
that closes the gap difference.  A drive without mechanical preload is
built with its gap adjusted, so ``ebias`` and ``single`` come with the
small gaps only; ``ebias`` is the 0.2 name of ``ebias-b0`` (:data:`ALIASES`).

Gains come from :func:`harness.servo.design.design` (python-control, PM >= 45 deg,
GM >= 6 dB, largest bandwidth) for the chosen loop.  Experiments run the
FMU with ``solver.internalStep = EXPERIMENT_STEP`` (docs/results.md gives the
check that this does not change the measured figures).
"""
from __future__ import annotations

import dataclasses


from double_worm_drive.model import DriveModel
from double_worm_drive.parameters import defaults, validate
from double_worm_drive.preload import assembly_force_for_gap

from harness.servo.defaults import CONTROLLERS, EXPERIMENT_STEP, control_step
from harness.servo.loop import LoopConfig

#: Drive families: plant overrides and torque law (the plant's gap: ``mesh.backlash``'s default).
FAMILIES = {
    "double": ({"drive.mode": 1}, "sync"),
    "double-ff": ({"drive.mode": 1}, "sync-ff"),
    "ebias": ({"drive.mode": 1, "preload.assemblyForce": 0.0}, "bias"),
    "single": ({"drive.mode": 0}, "single"),
}
#: Families offered at the default gap too: their mechanical preload closes it at assembly.
AT_DEFAULT_GAP = ("double", "double-ff")
#: Gear-mesh half-gaps [m] of the equal-gap variants ``<family>-<suffix>``.
GAPS = {"b0": 0.0, "b5": 5e-6, "b20": 20e-6}
#: Families whose gap variants keep the default drive's gear-mesh preload (mechanical preload).
EQUAL_PRELOAD = ("double", "double-ff")
#: Names of release 0.2 that now mean another drive (kept for one release): ``ebias`` ran at the
#: then-default gap of 0.
ALIASES = {"ebias": "ebias-b0"}

#: Every named drive: the default-gap families, then each family at each of :data:`GAPS`.
DRIVES = {}
for _family, (_base, _law) in FAMILIES.items():
    if _family in AT_DEFAULT_GAP:
        DRIVES[_family] = (_base, _law)
    for _suffix, _gap in GAPS.items():
        DRIVES[f"{_family}-{_suffix}"] = ({**_base, "mesh.backlash": _gap}, _law)
#: Conventional drives with the CNC's backlash compensation (MD32450; industrial servo, semi-closed only):
#: the set-point offset is measured at commissioning (:func:`harness.experiments.positioning.commission`).
BACKLASH_COMPENSATED = tuple(f"single-{suffix}-bc" for suffix in GAPS)
for _name in BACKLASH_COMPENSATED:
    DRIVES[_name] = DRIVES[_name[:-3]]
DRIVES.update({alias: DRIVES[name] for alias, name in ALIASES.items()})
#: Gap variants whose assembly force :func:`make_config` sets by :func:`equal_preload_force`.
_PRELOAD_FOR_GAP = frozenset(f"{family}-{suffix}" for family in EQUAL_PRELOAD for suffix in GAPS)
BIAS_TORQUE = 3.0  # N.m, electrical bias of the 'ebias' drive


#: Torque-distribution laws by name (``make_config(..., law=...)`` overrides the drive's own).
LAWS = ("sync", "sync-ff", "bias", "single")


def drive_plant(drive: str, overrides: dict | None = None, internal_step: float = EXPERIMENT_STEP) -> dict:
    """The FMU parameter overrides of a named drive (SI), with ``overrides`` on top.

    A mechanical-preload gap variant gets :func:`equal_preload_force` unless
    ``overrides`` sets ``preload.assemblyForce``.
    """
    if drive not in DRIVES:
        raise ValueError(f"unknown drive {drive!r}; choose from {', '.join(DRIVES)}")
    drive = ALIASES.get(drive, drive)
    if drive in BACKLASH_COMPENSATED:
        drive = drive[:-3]
    plant = {**DRIVES[drive][0], **(overrides or {}), "solver.internalStep": internal_step}
    if drive in _PRELOAD_FOR_GAP and "preload.assemblyForce" not in (overrides or {}):
        plant["preload.assemblyForce"] = equal_preload_force(plant)
    return plant


def make_config(drive: str, loop: str, overrides: dict | None = None, step: float | None = None,
                internal_step: float = EXPERIMENT_STEP, torque_limit: float = 20.0,
                controller: str = "industrial", law: str | None = None, tension: float = 0.0) -> LoopConfig:
    """A :class:`LoopConfig` for a named drive, loop (``"semi"`` or ``"full"``) and controller.

    ``controller``: ``"industrial"`` (the CNC servo of ``double_worm_drive.control.industrial`` at its
    servo clock), ``"pid"`` (one position PID) or ``"cascade"`` (P position loop around a PI velocity
    loop on the motor encoder), both at 1 kHz.  ``step`` defaults to the controller's
    (:func:`harness.servo.defaults.control_step`).  ``torque_limit`` [N.m]: the peak torque of each
    motor for the industrial servo, of the total demand for the baselines.  ``law``: a name from
    :data:`LAWS` to replace the drive's torque-distribution law (baselines only).  ``tension`` [N.m]:
    the industrial servo's electrical tension of a two-motor drive (``ServoSettings.tension_torque``).
    """
    if controller not in CONTROLLERS:
        raise ValueError(f"unknown controller {controller!r}; choose from {', '.join(CONTROLLERS)}")
    step = control_step(controller) if step is None else step
    plant = drive_plant(drive, overrides, internal_step)
    drive = ALIASES.get(drive, drive)
    if drive in BACKLASH_COMPENSATED and (controller != "industrial" or loop != "semi"):
        raise ValueError(f"{drive}: backlash compensation is offered with the industrial servo, semi-closed")
    if controller == "industrial":
        if law is not None:
            raise ValueError("the industrial servo has its own torque distribution; --law is for the baselines")
        config = industrial_config(drive, plant, loop, step, torque_limit)
        if tension:
            if config.servo.motors != 2:
                raise ValueError(f"{drive} has one motor: an electrical tension needs two")
            config.servo = dataclasses.replace(config.servo, tension_torque=float(tension))
            config.servo.validate()
        config.commission_backlash = drive in BACKLASH_COMPENSATED
        return config
    if tension:
        raise ValueError("the electrical tension is the industrial servo's option; the baselines' ebias law has "
                         "its own bias")
    # the baselines' laws and python-control design: imported here, as the industrial servo needs neither
    from harness.servo.laws import DirectionSplit, ElectricalBias, SingleMotor, SynchronizedPair

    law_name = DRIVES[drive][1]
    drive = drive[:-3] if drive in BACKLASH_COMPENSATED else drive
    if law is not None:
        if law not in LAWS:
            raise ValueError(f"unknown torque law {law!r}; choose from {', '.join(LAWS)}")
        law_name = law
    model = DriveModel(plant, assemble=False)
    check_servo_plant(model)
    n = model.total_ratio
    key = tuple(sorted(plant.items()))
    gains = designed_gains(key, loop, step, "pid", drive)
    cascade = designed_gains(key, loop, step, "cascade", drive) if controller == "cascade" else None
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


def equal_preload_force(plant: dict) -> float:
    """Assembly force [N] that gives ``plant`` at its gap the gear-mesh preload of the default gap and force.

    Closed form (:func:`double_worm_drive.preload.assembly_force_for_gap`),
    for the plant's own preset and stiffnesses.
    """
    k = DriveModel(plant, assemble=False).constants
    values = validate(plant)
    reference = defaults()
    return assembly_force_for_gap(k, values["preload.stiffness"], values["mesh.backlash"],
                                  reference["preload.assemblyForce"], reference["mesh.backlash"])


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


#: Designs computed here or handed in by another process (a sweep's parent), by (plant, loop, step, controller).
_SEEDED: dict = {}
#: Designs by (two-mass model, loop, step, controller): the cascade scan takes seconds.
_BY_MODEL: dict = {}


#: Progress hook: ``design_hook(drive, loop, controller)`` before a design that is neither cached nor seeded
#: (the command line installs :func:`harness.progress.design_notice`); None is silent.
design_hook = None


def designed_gains(plant_items: tuple, loop: str, step: float, controller: str, drive: str = "plant"):
    """Designed gains for a plant, loop, step and controller: a seeded design if present, else computed (cached).

    The design sees the plant only through its two-mass model
    (:func:`harness.servo.design.two_mass_model`), so plants with the same
    model (gap variants: the gap and the assembly force do not enter it)
    share one design.  ``drive`` only names the plant for :data:`design_hook`.
    """
    from harness.servo.design import two_mass_model

    key = (plant_items, loop, step, controller)
    if key in _SEEDED:
        return _SEEDED[key]
    model_key = (tuple(vars(two_mass_model(dict(plant_items))).values()), loop, step, controller)
    if model_key not in _BY_MODEL:
        if design_hook is not None:
            design_hook(drive, loop, controller)
        _BY_MODEL[model_key] = _designed(plant_items, loop, step, controller)
    _SEEDED[key] = _BY_MODEL[model_key]
    return _SEEDED[key]


def _designed(plant_items: tuple, loop: str, step: float, controller: str):
    """The python-control design of the gains (seconds for the cascade scan)."""
    from harness.servo.design import design, design_cascade

    return (design_cascade if controller == "cascade" else design)(dict(plant_items), loop, dt=step)["gains"]


def known_designs() -> dict:
    """Every design this process has computed or been given (to seed worker processes)."""
    return dict(_SEEDED)


def seed_designs(designs: dict) -> None:
    """Adopt designs computed elsewhere (:func:`known_designs` of another process)."""
    _SEEDED.update(designs)




#: Industrial designs by (plant without its gap and assembly force, loop, clock, limit): those two do not
#: enter the linearisation, so the gap variants share the loop design; the feed-forward is per plant.
_INDUSTRIAL: dict = {}


def industrial_config(drive: str, plant: dict, loop: str, step: float, torque_limit: float) -> LoopConfig:
    """A :class:`LoopConfig` with the industrial servo designed for ``plant`` and ``loop``."""
    from dataclasses import replace

    from double_worm_drive.control.feedforward import for_plant

    from harness.servo.design_cache import cached_design

    key = (tuple(sorted((k, v) for k, v in plant.items() if k not in ("mesh.backlash", "preload.assemblyForce"))),
           loop, step, torque_limit)
    if key not in _INDUSTRIAL:
        hook = design_hook
        # the disk cache (harness.servo.design_cache) announces only a design it computes
        _INDUSTRIAL[key] = cached_design(plant, loop, servo_clock=step, torque_limit=torque_limit,
                                         announce=None if hook is None else lambda: hook(drive, loop, "industrial"))
    model = DriveModel(plant)
    check_servo_plant(model)
    feedforward = for_plant(model.constants, model.outputs()["wormA.force"])
    settings = replace(_INDUSTRIAL[key]["settings"], feedforward=feedforward)
    return LoopConfig(gains=None, law=None, loop=loop, total_ratio=settings.total_ratio, torque_limit=torque_limit,
                      step=step, plant=plant, motors=settings.motors, delay=1, servo=settings,
                      design=_INDUSTRIAL[key])

