"""Experiments on the closed loop: lost motion and the ISO 230-2 bidirectional test.

Every experiment returns a dict of metrics and raw data (angles in arcsec at
the table, measured by the table angle, i.e. ground truth).  Positions are
approached in two stages: a fast move to ``approach`` short of the target
(beyond it on the far side for a negative approach), then a slow final move
whose deceleration (``SLOW`` a_max x table inertia = 0.9 N.m) stays below the
table's friction torque, so the table comes to rest on the flank that drove
it; then a hold, at whose end the position is read (mean of the last 20 ms).

A run whose table comes to rest farther from a target than ``approach``
(:data:`APPROACH`, 619 arcsec) never reached the start of its final move: the
drive is **jammed** (the table did not follow the commanded traverse while
every FMU step was accepted), and the run's ``status`` says so
(:func:`run_status`).  Its figures are then not positioning errors.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from harness.metrics.duty import motor_duty, standstill_hunting, window_samples
from harness.metrics.iso230 import evaluate
from harness.progress import ProgressCallback
from harness.servo.loop import LoopConfig, run_loop
from harness.servo.references import sequence
from harness.units import ARCSEC_PER_RAD

FAST = (3.0, 10.0)      # rad/s, rad/s^2: rapid traverse of a rotary table (29 r/min)
SLOW = (8e-3, 0.02)     # final approach: worm sliding 0.055 m/s (5.5 x Stribeck), table 8 x Stribeck
APPROACH = 3e-3         # rad (619 arcsec): reaches the slow speed and takes up any gap and wind-up
HOLD = 0.3              # s
READ_WINDOW = 0.02      # s
#: Dwell window [s] at the end of each hold over which the standstill hunting (peak-to-peak) is taken.
HUNTING_WINDOW = 0.1
#: Peak and continuous (RMS) torque ratings of each motor [N.m]: the same motor on every drive.  A servo
#: motor's peak is typically about three times its continuous rating; 20 N.m is the release-0.2 limit.
MOTOR_PEAK_TORQUE = 20.0
MOTOR_RMS_TORQUE = 7.0


def servo_report(record: np.ndarray, config: LoopConfig, read_times) -> dict:
    """The motors' peak and RMS torque against their ratings, and the standstill hunting at each read [arcsec]."""
    motors = {"motorA": record["motorA.torque"]}
    if config.motors == 2:
        motors["motorB"] = record["motorB.torque"]
    hunting = standstill_hunting(record["time"], record["table.angle"] * ARCSEC_PER_RAD, read_times, HUNTING_WINDOW)
    return {"motor_duty": motor_duty(record["time"], motors, MOTOR_PEAK_TORQUE, MOTOR_RMS_TORQUE),
            "motor_ratings": {"peak_Nm": MOTOR_PEAK_TORQUE, "rms_Nm": MOTOR_RMS_TORQUE},
            "standstill_hunting_window_s": HUNTING_WINDOW,
            "standstill_hunting_arcsec": hunting["max"], "standstill_hunting_per_dwell_arcsec": hunting["per_dwell"]}


#: ``status`` of a run whose table reached every target within the final approach.
OK = "ok"
#: ``status`` of a run whose table stopped farther from a target than the final approach (:func:`run_status`).
JAMMED = "jammed"


def run_status(misses_arcsec, approach: float = APPROACH) -> dict:
    """``status``, ``largest_miss_arcsec`` and ``jam_limit_arcsec`` of a run from its read offsets [arcsec].

    The run is :data:`JAMMED` when any read position lies farther from its
    target than the final approach distance ``approach`` [rad]: the table
    never reached the start of its slow final move to that target.
    """
    largest = float(np.max(np.abs(np.asarray(misses_arcsec, dtype=float)), initial=0.0))
    limit = approach * ARCSEC_PER_RAD
    return {"status": JAMMED if not largest <= limit else OK, "largest_miss_arcsec": largest,
            "jam_limit_arcsec": limit}


def _positioning(target: float, side: int, approach: float, hold: float) -> list[tuple]:
    """Moves that approach ``target`` from below (side -1, moving up) or above (side +1, moving down)."""
    return [(target + side * approach, 0.0, *FAST), (target, hold, *SLOW)]


def _read(record: np.ndarray, times: list[float], window: float = READ_WINDOW) -> np.ndarray:
    angle = record["table.angle"]
    # a contiguous copy of the window, as the boolean mask gave, so that the mean sums alike
    return np.array([np.ascontiguousarray(angle[sel]).mean() for sel in window_samples(record["time"], times, window)])


#: Commissioning of the backlash compensation: one position [rad], its approach as in the lost-motion test.
COMMISSIONING_POSITION = math.radians(30.0)
_COMMISSIONED: dict = {}


def commission(master, config: LoopConfig) -> LoopConfig:
    """The configuration with its backlash compensation measured, as at a machine's commissioning.

    The lost motion of the uncompensated axis at one position (:data:`COMMISSIONING_POSITION`, one
    approach from each side at the slow approach speed) becomes the MD32450-style reversal offset; the
    experiments then score it at other positions and speeds.  A configuration without
    ``commission_backlash`` is returned unchanged.  Measured once per plant and servo in a process.
    """
    if not config.commission_backlash:
        return config
    key = (tuple(sorted(config.plant.items())), config.servo)
    if key not in _COMMISSIONED:
        bare = dataclasses.replace(config, commission_backlash=False)
        result, _ = lost_motion(master, bare, [COMMISSIONING_POSITION], repeats=1)
        _COMMISSIONED[key] = max(0.0, result["lost_motion_arcsec"] / ARCSEC_PER_RAD)
    servo = dataclasses.replace(config.servo, backlash_compensation=_COMMISSIONED[key])
    return dataclasses.replace(config, servo=servo, commission_backlash=False)


def lost_motion(master, config: LoopConfig, positions, repeats: int = 3, approach: float = APPROACH,
                hold: float = HOLD, progress: ProgressCallback | None = None) -> tuple[dict, np.ndarray]:
    """Approach each position from each side ``repeats`` times; lost motion in arcsec.

    Lost motion at a position is the mean offset (table angle minus target)
    after approaches from the + side (coming down) minus the mean after
    approaches from the - side (coming up); the experiment's value is the mean
    over positions.  A drive whose table lags the motor has a positive lost motion.
    The result includes :func:`run_status`.
    """
    moves, labels = [(positions[0] - approach, 0.0, *FAST)], []  # from the table's rest at 0
    for p in positions:
        for r in range(repeats):
            for side in (-1, 1):
                moves += _positioning(p, side, approach, hold)
                labels.append((p, r, side))
    ref, reads = sequence(moves, 0.0, *FAST)
    stop = math.ceil(reads[-1] / config.step) * config.step
    record = run_loop(master, config, ref, round(stop, 9), progress=progress)
    read = _read(record, reads[2::2])
    offsets = {"+": [[] for _ in positions], "-": [[] for _ in positions]}
    for (p, r, side), angle in zip(labels, read):
        i = list(positions).index(p)
        offsets["+" if side > 0 else "-"][i].append((angle - p) * ARCSEC_PER_RAD)
    per_pos = [float(np.mean(offsets["+"][i]) - np.mean(offsets["-"][i])) for i in range(len(positions))]
    return {"positions_deg": [math.degrees(p) for p in positions], "repeats": repeats,
            "offsets_plus_side_arcsec": offsets["+"], "offsets_minus_side_arcsec": offsets["-"],
            "lost_motion_per_position_arcsec": per_pos, "lost_motion_arcsec": float(np.mean(per_pos)),
            **servo_report(record, config, reads[2::2]), **run_status(offsets["+"] + offsets["-"], approach)}, record


def iso230_test(master, config: LoopConfig, targets, runs: int = 5, overrun: float = math.radians(3.0),
                approach: float = APPROACH, hold: float = HOLD,
                progress: ProgressCallback | None = None) -> tuple[dict, np.ndarray]:
    """ISO 230-2 linear test cycle: ``runs`` up-and-down passes over ``targets`` [rad] with overrun.

    Up passes approach every target from below in increasing order, overrun
    past the last one, then the down pass approaches them from above in
    decreasing order and overruns below the first.  Returns the evaluation of
    :func:`harness.metrics.iso230.evaluate` (arcsec) with the raw deviations and
    :func:`run_status`, and the co-simulation record.
    """
    targets = np.sort(np.asarray(targets, dtype=float))
    start = targets[0] - overrun
    moves, index = [(start, 0.0, *FAST)], []  # from the table's rest at 0 to the start of the cycle
    for j in range(runs):
        for i, p in enumerate(targets):
            moves += _positioning(p, -1, approach, hold)
            index.append(("up", i, j))
        moves.append((targets[-1] + overrun, 0.0, *FAST))
        for i in range(len(targets) - 1, -1, -1):
            moves += _positioning(targets[i], 1, approach, hold)
            index.append(("down", i, j))
        moves.append((start, 0.0, *FAST))
    ref, reads = sequence(moves, 0.0, *FAST)
    read_times = [reads[k] for k, mv in enumerate(moves) if mv[1] > 0]
    stop = math.ceil(reads[-1] / config.step) * config.step
    record = run_loop(master, config, ref, round(stop, 9), progress=progress)
    read = _read(record, read_times)
    dev = {"up": np.zeros((len(targets), runs)), "down": np.zeros((len(targets), runs))}
    for (direction, i, j), angle in zip(index, read):
        dev[direction][i, j] = (angle - targets[i]) * ARCSEC_PER_RAD
    metrics = evaluate(dev["up"], dev["down"])
    result = {"targets_deg": np.degrees(targets).tolist(), "runs": runs,
              "deviations_up_arcsec": dev["up"].tolist(), "deviations_down_arcsec": dev["down"].tolist()}
    result.update({k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in metrics.items()})
    result.update(servo_report(record, config, read_times))
    result.update(run_status([dev["up"], dev["down"]], approach))
    return result, record
