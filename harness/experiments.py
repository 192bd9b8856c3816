"""Experiments on the closed loop: lost motion and the ISO 230-2 bidirectional test.

Every experiment returns a dict of metrics and raw data (angles in arcsec at
the table, measured by the table angle, i.e. ground truth).  Positions are
approached in two stages: a fast move to ``approach`` short of the target
(beyond it on the far side for a negative approach), then a slow final move
whose deceleration (``SLOW`` a_max x table inertia = 0.9 N.m) stays below the
table's friction torque, so the table comes to rest on the flank that drove
it; then a hold, at whose end the position is read (mean of the last 20 ms).
"""
from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Callable

import numpy as np

from harness.iso230 import evaluate
from harness.loop import LoopConfig, run_loop, sequence

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "fmu_src"))
from wormdrive_model import DriveModel  # noqa: E402

ARCSEC = 180.0 * 3600.0 / math.pi
FAST = (3.0, 10.0)      # rad/s, rad/s^2: rapid traverse of a rotary table (29 r/min)
SLOW = (8e-3, 0.02)     # final approach: worm sliding 0.055 m/s (5.5 x Stribeck), table 8 x Stribeck
APPROACH = 3e-3         # rad (206 arcsec): reaches the slow speed and takes up any gap and wind-up
HOLD = 0.3              # s
READ_WINDOW = 0.02      # s


def _positioning(target: float, side: int, approach: float, hold: float) -> list[tuple]:
    """Moves that approach ``target`` from below (side -1, moving up) or above (side +1, moving down)."""
    return [(target + side * approach, 0.0, *FAST), (target, hold, *SLOW)]


def _read(record: np.ndarray, times: list[float], window: float = READ_WINDOW) -> np.ndarray:
    t = record["time"]
    out = []
    for tr in times:
        sel = (t > tr - window - 1e-9) & (t <= tr + 1e-9)
        out.append(record["table.angle"][sel].mean())
    return np.array(out)


def lost_motion(master, config: LoopConfig, positions, repeats: int = 3, approach: float = APPROACH,
                hold: float = HOLD, progress: Callable[[int, int], None] | None = None) -> tuple[dict, np.ndarray]:
    """Approach each position from each side ``repeats`` times; lost motion in arcsec.

    Lost motion at a position is the mean offset (table angle minus target)
    after approaches from the + side (coming down) minus the mean after
    approaches from the - side (coming up); the experiment's value is the mean
    over positions.  A drive whose table lags the motor has a positive lost motion.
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
        offsets["+" if side > 0 else "-"][i].append((angle - p) * ARCSEC)
    per_pos = [float(np.mean(offsets["+"][i]) - np.mean(offsets["-"][i])) for i in range(len(positions))]
    return {"positions_deg": [math.degrees(p) for p in positions], "repeats": repeats,
            "offsets_plus_side_arcsec": offsets["+"], "offsets_minus_side_arcsec": offsets["-"],
            "lost_motion_per_position_arcsec": per_pos, "lost_motion_arcsec": float(np.mean(per_pos))}, record


def iso230_test(master, config: LoopConfig, targets, runs: int = 5, overrun: float = math.radians(3.0),
                approach: float = APPROACH, hold: float = HOLD,
                progress: Callable[[int, int], None] | None = None) -> tuple[dict, np.ndarray]:
    """ISO 230-2 linear test cycle: ``runs`` up-and-down passes over ``targets`` [rad] with overrun.

    Up passes approach every target from below in increasing order, overrun
    past the last one, then the down pass approaches them from above in
    decreasing order and overruns below the first.  Returns the evaluation of
    :func:`harness.iso230.evaluate` (arcsec) with the raw deviations, and the
    co-simulation record.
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
        dev[direction][i, j] = (angle - targets[i]) * ARCSEC
    metrics = evaluate(dev["up"], dev["down"])
    result = {"targets_deg": np.degrees(targets).tolist(), "runs": runs,
              "deviations_up_arcsec": dev["up"].tolist(), "deviations_down_arcsec": dev["down"].tolist()}
    result.update({k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in metrics.items()})
    return result, record


def sine_reference(amplitude: float, frequency: float):
    """theta = A sin(2 pi f t) [rad] and its velocity."""
    w = 2 * math.pi * frequency

    def ref(t: float) -> tuple[float, float]:
        return amplitude * math.sin(w * t), amplitude * w * math.cos(w * t)

    return ref


def triangle_reference(amplitude: float, speed: float, accel: float, cycles: int):
    """Triangular reference between -A and +A at ``speed`` [rad/s], reversals rounded by ``accel``."""
    moves = [(amplitude, 0.0)] + [(-amplitude, 0.0), (amplitude, 0.0)] * cycles
    ref, reads = sequence(moves, 0.0, speed, accel)
    return ref, reads[-1]


def reversal(master, config: LoopConfig, kind: str = "sine", amplitude: float = math.radians(0.5),
             frequency: float = 0.5, speed: float = 0.02, accel: float = 1.0, cycles: int = 2,
             window: float = 0.1, progress=None) -> tuple[dict, np.ndarray]:
    """Track a sine or triangle with direction reversals; spike, delay and RMS error in arcsec / s."""
    from harness.metrics import reversal_metrics

    if kind == "sine":
        ref = sine_reference(amplitude, frequency)
        stop = cycles / frequency
    elif kind == "triangle":
        ref, stop = triangle_reference(amplitude, speed, accel, cycles)
    else:
        raise ValueError(f"reference kind must be 'sine' or 'triangle', not {kind!r}")
    stop = round(math.ceil(stop / config.step) * config.step, 9)
    record = run_loop(master, config, ref, stop, progress=progress)
    v_ref = np.array([ref(t)[1] for t in record["time"]])
    m = reversal_metrics(record["time"], record["reference"] * ARCSEC, record["table.angle"] * ARCSEC,
                         v_ref, window=window)
    result = {"kind": kind, "amplitude_deg": math.degrees(amplitude), "window_s": window,
              "reversal_times_s": m["reversal_times_s"], "spikes_arcsec": m["spikes"], "delays_s": m["delays_s"],
              "spike_max_arcsec": m["spike_max"], "delay_mean_s": m["delay_mean_s"],
              "delay_threshold_arcsec": m["threshold"], "rms_error_arcsec": m["rms_error"]}
    return result, record


def hold_at_rest(master, config: LoopConfig, target: float = 1e-3, settle: float = 1.0, observe: float = 1.0,
                 progress=None) -> tuple[dict, np.ndarray]:
    """Move to ``target``, wait ``settle`` s, then look for a limit cycle over ``observe`` s (arcsec, s)."""
    from harness.metrics import limit_cycle

    ref, reads = sequence([(target, settle + observe)], 0.0, *SLOW)
    stop = round(math.ceil(reads[-1] / config.step) * config.step, 9)
    record = run_loop(master, config, ref, stop, progress=progress)
    sel = record["time"] >= reads[-1] - observe
    lc = limit_cycle(record["time"][sel], record["table.angle"][sel] * ARCSEC, min_amplitude=0.01)
    return {"target_deg": math.degrees(target), "amplitude_arcsec": lc["amplitude"], "period_s": lc["period_s"],
            "limit_cycle": lc["oscillating"],
            "mean_error_arcsec": float(np.mean((target - record["table.angle"][sel]) * ARCSEC))}, record


def preload_sweep(master, preloads, steady_load: float, disturbance: float, frequency: float = 10.0,
                  cycles: int = 4, ramp: float = 0.1, backlash: float = 10e-6, threshold: float = 0.5,
                  step: float = 1e-3, progress=None) -> dict:
    """Lost motion of the double drive under a steady plus alternating table load, against the preload.

    Both motors are unpowered: the self-locking worms hold, so no controller
    takes part.  The table load ramps (cosine, ``ramp`` s) to ``steady_load``
    [N.m] and then alternates by +-``disturbance`` at ``frequency`` [Hz], like a
    milling cutter's tooth-pass torque.  Lost motion is the table's
    peak-to-peak angle over the last two cycles minus the elastic part
    2 disturbance / K (K: the drive's table stiffness with every contact
    closed, the worms stuck and the table bearing sliding, from the model's
    linearisation), in arcsec.  A preload is sufficient when neither mesh
    leaves its flank and the lost motion is below ``threshold``.  (A very small
    preload can also show little lost motion: the loaded deflection then
    exceeds the gap and mesh B closes on its *other* flank; that case counts as
    separated.)

    The analytic estimate is :func:`analytic_min_preload`.
    """
    t1 = ramp + 0.05
    stop = round(t1 + cycles / frequency, 9)
    w = 2 * math.pi * frequency

    def load(t):
        base = steady_load * (0.5 - 0.5 * math.cos(math.pi * min(t / ramp, 1.0)))
        return base + (disturbance * math.sin(w * (t - t1)) if t > t1 else 0.0)

    rows = []
    for n, f0 in enumerate(preloads):
        params = {"drive.mode": 1, "mesh.backlash": backlash, "preload.assemblyForce": float(f0),
                  "solver.internalStep": 4e-5}
        model = DriveModel(params)
        p0 = model.outputs()["meshA.force"]
        # elastic reference: worms stuck (they self-lock), table bearing sliding (the load is far above it)
        sliding_table = DriveModel({**params, "table.coulombTorque": 0.0, "table.staticTorque": 0.0}, assemble=False)
        kmat = np.array(sliding_table.stiffness_matrix())
        stiffness = 1.0 / np.linalg.solve(kmat, np.eye(len(kmat))[0])[0]
        data = master.run(stop, step, lambda t, y: {"table.loadTorque": load(t)}, parameters=params)
        sel = data["time"] >= stop - 2.0 / frequency
        ptp = float(np.ptp(data["table.angle"][sel])) * ARCSEC
        elastic = 2.0 * disturbance / stiffness * ARCSEC
        separated = bool(np.any(data["meshA.contact"][sel] != 1) or np.any(data["meshB.contact"][sel] != -1))
        rows.append({"preload_N": float(f0), "mesh_preload_N": float(p0),
                     "separation_load_Nm": float(2 * abs(p0) * model.r2),
                     "ptp_arcsec": ptp, "elastic_ptp_arcsec": elastic, "lost_motion_arcsec": ptp - elastic,
                     "mesh_separated": separated})
        if progress:
            progress(n + 1, len(preloads))
    ok = [r["preload_N"] for r in rows if r["lost_motion_arcsec"] < threshold and not r["mesh_separated"]]
    analytic = analytic_min_preload({"drive.mode": 1, "mesh.backlash": backlash}, abs(steady_load) + disturbance)
    return {"steady_load_Nm": steady_load, "disturbance_Nm": disturbance, "frequency_Hz": frequency,
            "backlash_m": backlash, "threshold_arcsec": threshold, "rows": rows,
            "smallest_sufficient_preload_N": min(ok) if ok else None, **analytic}


def analytic_min_preload(params: dict, max_load: float) -> dict:
    """Smallest assembly force F_0 [N] whose preload holds a table load of ``max_load`` [N.m].

    Symmetric chains with the worm shafts held: each worm is pushed by the
    spring (F_0 - 2 k_p z) against its axial support k_ax z and its mesh path
    k_path = 1 / (1/k_w + (r_wh/r1)^2 / k_m) (worm mesh in series with the gear
    mesh referred to the worm axis).  The path carries force only beyond the
    gap travel z_gap = r_wh b / r1, so the gear-mesh preload is affine in F_0:

        P0 = gamma (F_0 - F_gap),  F_gap = (k_ax + 2 k_p) z_gap,
        gamma = (r_wh / r1) k_path / (k_ax + 2 k_p + k_path)

    (thread friction's axial component, tan^2 lambda ~ 0.3 %, neglected).  A
    table load T splits equally between the chains, so mesh B separates at
    T_sep = 2 P0 r2, giving F_0,min = F_gap + max_load / (2 gamma r2).
    """
    m = DriveModel(params, assemble=False)
    k_path = 1.0 / (1.0 / m.k_w + (m.r_wh / m.r1) ** 2 / m.k_m)
    k_axial = m.k_ax + 2.0 * m.params["preload.stiffness"]
    gamma = (m.r_wh / m.r1) * k_path / (k_axial + k_path)
    f_gap = k_axial * m.r_wh * m.params["mesh.backlash"] / m.r1
    return {"analytic_preload_N": f_gap + max_load / (2.0 * gamma * m.r2), "gap_closing_force_N": f_gap,
            "mesh_preload_per_assembly_force": gamma}
