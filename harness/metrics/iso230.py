"""ISO 230-2 (2006 and later) positioning-accuracy evaluation: pure functions on arrays.

Notation of ISO 230-2: targets i = 1..m, runs j = 1..n per approach direction;
``up`` is the positive (increasing-position) approach, ``down`` the negative.
Deviations x_ij = P_ij - P_i (measured minus target), in any consistent unit.

Per target: mean unidirectional deviations x̄↑, x̄↓, mean bidirectional
deviation x̄ = (x̄↑ + x̄↓)/2, reversal value B_i = x̄↑ - x̄↓, estimators of
standard uncertainty s↑, s↓ (n - 1 in the denominator), unidirectional
repeatabilities R↑ = 4 s↑, R↓ = 4 s↓, bidirectional repeatability
R_i = max(2 s↑ + 2 s↓ + |B_i|, R↑, R↓).

Axis: B = max |B_i|, B̄ = mean B_i, R = max R_i (R↑, R↓ likewise per direction),
E = max(x̄↑, x̄↓) - min(x̄↑, x̄↓) over all targets (E↑, E↓ per direction),
M = max x̄ - min x̄, A = max(x̄↑ + 2s↑, x̄↓ + 2s↓) - min(x̄↑ - 2s↑, x̄↓ - 2s↓)
(A↑, A↓ per direction).
"""
from __future__ import annotations

import numpy as np


def evaluate(dev_up, dev_down) -> dict:
    """ISO 230-2 quantities from deviations ``dev_up[i, j]`` and ``dev_down[i, j]``.

    Both arrays have shape (m targets, n runs), n >= 2.  Returns a dict with
    per-target arrays (``mean_up``, ``mean_down``, ``mean``, ``B_i``, ``s_up``,
    ``s_down``, ``R_up_i``, ``R_down_i``, ``R_i``) and axis values (``B``,
    ``B_mean``, ``R``, ``R_up``, ``R_down``, ``E``, ``E_up``, ``E_down``, ``M``,
    ``A``, ``A_up``, ``A_down``) in the deviations' unit.
    """
    up = np.asarray(dev_up, dtype=float)
    down = np.asarray(dev_down, dtype=float)
    if up.ndim != 2 or up.shape != down.shape:
        raise ValueError(f"deviation arrays must both be (targets, runs); got {up.shape} and {down.shape}")
    if up.shape[1] < 2:
        raise ValueError("ISO 230-2 needs at least 2 runs per direction to estimate s")
    if not (np.all(np.isfinite(up)) and np.all(np.isfinite(down))):
        raise ValueError("deviations must be finite")
    mean_up, mean_down = up.mean(axis=1), down.mean(axis=1)
    s_up, s_down = up.std(axis=1, ddof=1), down.std(axis=1, ddof=1)
    mean_bi = 0.5 * (mean_up + mean_down)
    b_i = mean_up - mean_down
    r_up_i, r_down_i = 4 * s_up, 4 * s_down
    r_i = np.maximum.reduce([2 * s_up + 2 * s_down + np.abs(b_i), r_up_i, r_down_i])
    both = np.concatenate([mean_up, mean_down])
    return {
        "mean_up": mean_up, "mean_down": mean_down, "mean": mean_bi, "B_i": b_i,
        "s_up": s_up, "s_down": s_down, "R_up_i": r_up_i, "R_down_i": r_down_i, "R_i": r_i,
        "B": float(np.max(np.abs(b_i))), "B_mean": float(np.mean(b_i)),
        "R": float(np.max(r_i)), "R_up": float(np.max(r_up_i)), "R_down": float(np.max(r_down_i)),
        "E": float(both.max() - both.min()),
        "E_up": float(np.ptp(mean_up)), "E_down": float(np.ptp(mean_down)),
        "M": float(np.ptp(mean_bi)),
        "A": float(max(np.max(mean_up + 2 * s_up), np.max(mean_down + 2 * s_down))
                   - min(np.min(mean_up - 2 * s_up), np.min(mean_down - 2 * s_down))),
        "A_up": float(np.max(mean_up + 2 * s_up) - np.min(mean_up - 2 * s_up)),
        "A_down": float(np.max(mean_down + 2 * s_down) - np.min(mean_down - 2 * s_down)),
    }


def rotary_targets(m: int = 9, seed: int = 230) -> np.ndarray:
    """``m`` >= 8 target angles [rad] over one turn, cardinal angles included, irregularly spaced.

    The cardinal angles 0, 90, 180, 270 deg are targets; the others lie
    between them at pseudo-random (seeded, hence reproducible) positions kept
    at least 10 deg from any other target, so that periodic errors of the
    gears and encoder are not sampled at one phase (ISO 230-2, 5.3.2).
    """
    if m < 8:
        raise ValueError("ISO 230-2 rotary test needs at least 8 targets")
    rng = np.random.default_rng(seed)
    targets = [0.0, 90.0, 180.0, 270.0]
    while len(targets) < m:
        cand = float(rng.uniform(5.0, 355.0))
        if all(min(abs(cand - t), 360 - abs(cand - t)) >= 10.0 for t in targets):
            targets.append(round(cand, 3))
    return np.radians(np.sort(targets))
