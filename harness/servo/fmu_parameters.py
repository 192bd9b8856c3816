"""A loop configuration as the controller FMU's parameter values: one table per controller and per torque law.

:func:`parameters` is the one mapping from a :class:`harness.servo.loop.LoopConfig`
(gains of the python-control design, torque law, encoders, limits, or the industrial
servo's settings) to ``PositionController.fmu``'s parameters
(``double_worm_drive.controller_interface``).  The harness steps the very axis those
parameters build (``double_worm_drive.controller_axis.axis_for``), so the harness and the
FMU run one controller.  Each law and controller maps through a row of
:data:`LAW_PARAMETERS` or :data:`CONTROLLER_PARAMETERS`: FMU parameter -> attribute path.
"""
from __future__ import annotations

from double_worm_drive.controller_interface import servo_parameters

from harness.servo.laws import DirectionSplit, ElectricalBias, SingleMotor, SynchronizedPair

#: Torque law type -> (law.kind, {FMU parameter: attribute of the law}).
LAW_PARAMETERS = {
    SingleMotor: (0, {}),
    DirectionSplit: (1, {"law.holdTorque": "hold_torque", "law.dragTorque": "drag_torque"}),
    ElectricalBias: (2, {"law.biasTorque": "bias_torque", "law.fadeTorque": "fade_torque"}),
    SynchronizedPair: (3, {"law.holdTorque": "hold_torque", "law.dragTorque": "drag_torque", "sync.kp": "gains.kp",
                           "sync.ki": "gains.ki", "sync.kd": "gains.kd", "sync.tf": "gains.tf"}),
}
#: Baseline controller -> (controller.kind, {FMU parameter: attribute of the LoopConfig}).
CONTROLLER_PARAMETERS = {
    "pid": (0, {"pid.kp": "gains.kp", "pid.ki": "gains.ki", "pid.kd": "gains.kd", "pid.tf": "gains.tf",
                "pid.kff": "k_ff"}),
    "cascade": (1, {"cascade.kv": "cascade.kv", "cascade.kpv": "cascade.kp_v", "cascade.kiv": "cascade.ki_v"}),
}


def _attribute(obj, path: str):
    for name in path.split("."):
        obj = getattr(obj, name)
    return 0.0 if obj is None else obj  # ElectricalBias.fade_torque None: constant bias, the FMU's 0


def _mapped(obj, table: dict) -> dict:
    return {name: _attribute(obj, path) for name, path in table.items()}


def law_parameters(law, config) -> dict:
    """The FMU parameters of torque ``law`` in loop ``config`` (``ValueError`` if the FMU has no equivalent)."""
    if type(law) not in LAW_PARAMETERS:
        raise ValueError(f"no controller-FMU equivalent of torque law {law!r}")
    if isinstance(law, SynchronizedPair) and (law.offset != 0.0 or law.torque_limit != config.torque_limit
                                              or law.dt != config.step or law.motor_counts != config.motor_counts):
        raise ValueError("the controller FMU's synchronised pair has offset 0 and the loop's torque limit, "
                         "sample time and motor encoder")
    kind, table = LAW_PARAMETERS[type(law)]
    return {"law.kind": kind, **_mapped(law, table)}


def parameters(config, reference: dict | None = None) -> dict:
    """Controller FMU parameters [SI] for ``config``; ``reference`` adds ``reference.*`` parameters."""
    if config.servo is not None:
        p = servo_parameters(config.servo)
    else:
        name = "cascade" if config.cascade is not None else "pid"
        kind, table = CONTROLLER_PARAMETERS[name]
        p = {"controller.kind": kind, "controller.sampleTime": config.step,
             "controller.torqueLimit": config.torque_limit,
             "controller.antiwindup": 0 if config.antiwindup == "clamping" else 1,
             "feedback.loop": 0 if config.loop == "semi" else 1, "feedback.motors": config.motors,
             "drive.totalRatio": config.total_ratio, "encoder.motorCounts": config.motor_counts,
             "encoder.tableCounts": config.table_counts, "law.fadeSpeed": config.ff_fade_speed,
             **_mapped(config, table), **law_parameters(config.law, config)}
    if reference:
        p.update({f"reference.{k}": v for k, v in reference.items()})
    return p
