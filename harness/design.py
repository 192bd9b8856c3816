"""Linearised plant and PID gain design with python-control.

The linear plant is a two-mass model derived from the same parameters as the
FMU (through the pure model in ``fmu_src``):

* motor side, referred to the table: J1 = n_motors J_m N^2 (N = i_w r2/r1);
* load side: J2 = I_t + n_chains I_p (r2/r1)^2 (small gears and wheels move with the table
  through the stiff gear mesh);
* drive stiffness K at the table: static condensation of the model's
  stiffness matrix with the motors held and every friction element sliding
  (no stick springs), i.e. worm meshes, axial supports, preload spring and
  gear meshes at k_m;
* damping c from the mesh damping ratio on that two-mass mode.

Input: total motor torque u [N.m] (applied as N u at the table side, no
efficiency loss: the loss only lowers the loop gain, so margins computed
without it are the conservative ones).  Outputs: the table angle (fully
closed loop) or the motor angle divided by N (semi-closed loop).  Worm and
bearing friction are not in the linear model; they are the nonlinear
disturbances the co-simulation measures.
"""
from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from pathlib import Path

import control as ct
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "fmu_src"))

from harness.controllers import PIDGains  # noqa: E402
from wormdrive_model import DriveModel  # noqa: E402


@dataclass(frozen=True)
class TwoMass:
    """Two-mass drive model referred to the table [kg.m2, N.m/rad, N.m.s/rad] and total ratio N."""

    J1: float
    J2: float
    K: float
    c: float
    N: float

    @property
    def resonance(self) -> float:
        """Anti-resonance-free natural frequency sqrt(K (J1 + J2) / (J1 J2)) [rad/s]."""
        return math.sqrt(self.K * (self.J1 + self.J2) / (self.J1 * self.J2))

    def plant(self, loop: str) -> ct.TransferFunction:
        """Table angle [rad] (``"full"``) or motor angle / N (``"semi"``) per motor torque u [N.m]."""
        J1, J2, K, c, N = self.J1, self.J2, self.K, self.c, self.N
        den = np.polymul([1, 0, 0], [J1 * J2, c * (J1 + J2), K * (J1 + J2)])
        num = [N * c, N * K] if loop == "full" else [N * J2, N * c, N * K]
        if loop not in ("full", "semi"):
            raise ValueError(f"loop must be 'semi' or 'full', not {loop!r}")
        return ct.tf(num, den)


def two_mass_model(params: dict) -> TwoMass:
    """The :class:`TwoMass` model of the drive described by FMU ``params``."""
    rigid_free = {**params, "worm.frictionCoefficient": 0.0, "worm.staticFrictionCoefficient": 0.0,
                  "table.coulombTorque": 0.0, "table.staticTorque": 0.0}
    model = DriveModel(rigid_free, assemble=False)
    kmat = np.array(model.stiffness_matrix())
    n = model.n_coords
    held = [model.chain_coords(c)["phi"] for c in range(model.n_chains)] if not model.rigid else []
    free = [i for i in range(n) if i not in held]
    kff = kmat[np.ix_(free, free)]
    load = np.zeros(len(free))
    load[free.index(0)] = 1.0
    theta = np.linalg.solve(kff, load)
    K = 1.0 / theta[free.index(0)]
    N = model.i_w * model.rho
    # a rigid worm stage carries the reflected motor inertia in I_p: give it back to the motor side
    pinion = model.I_p - (model.J_m * model.i_w ** 2 if model.rigid else 0.0)
    J1 = model.n_chains * model.J_m * N ** 2
    J2 = model.I_t + model.n_chains * pinion * model.rho ** 2
    zeta = model.params["mesh.dampingRatio"]
    c = 2 * zeta * math.sqrt(K * J1 * J2 / (J1 + J2))
    return TwoMass(J1, J2, K, c, N)


def pid_for_bandwidth(model: TwoMass, omega_c: float, tf_ratio: float = 10.0) -> PIDGains:
    """PID gains [per rad of table error] placing the crossover near ``omega_c`` [rad/s].

    Rigid-body tuning on J = J1 + J2: the PD zero at omega_c / 3, the
    integrator zero at omega_c / 10 and the derivative filter at
    tf_ratio * omega_c, giving about 50 deg of phase margin before the
    sampling delay and the resonance (checked by :func:`margins`).
    """
    J = (model.J1 + model.J2) / model.N  # per motor-torque unit
    kd = J * omega_c / math.sqrt(3.0)
    kp = kd * omega_c / 3.0
    ki = kp * omega_c / 10.0
    return PIDGains(kp=kp, ki=ki, kd=kd, tf=1.0 / (tf_ratio * omega_c))


def margins(model: TwoMass, gains: PIDGains, dt: float, loop: str) -> dict:
    """Gain margin [dB], phase margin [deg], crossover [rad/s] and closed-loop bandwidth [rad/s].

    The loop is discrete: c2d(C, tustin) times c2d(P, zoh) at the sample time
    ``dt``.  A PID around a double integrator is conditionally stable (the
    phase is below -180 deg at low frequency), so the gain margin reported is
    the *upper* one: at the first -180 deg phase crossing above the gain
    crossover.  The frequency response is evaluated on a dense grid up to
    Nyquist and stability is checked from the closed-loop poles.
    """
    c_d = ct.c2d(gains.transfer_function(), dt, "tustin")
    p_d = ct.c2d(model.plant(loop), dt, "zoh")
    loop_tf = c_d * p_d
    w = np.logspace(-1, math.log10(math.pi / dt) - 1e-4, 20000)
    resp = loop_tf(np.exp(1j * w * dt))
    mag = np.abs(resp)
    phase = np.degrees(np.unwrap(np.angle(resp)))
    # phase referred so that the low-frequency end of a type-3 loop sits near -270 deg
    phase -= 360.0 * np.round((phase[0] + 270.0) / 360.0)
    cross = np.nonzero((mag[:-1] >= 1.0) & (mag[1:] < 1.0))[0]
    k = cross[-1] if len(cross) else None
    wc = float(w[k]) if k is not None else float("nan")
    pm = float(180.0 + phase[k]) if k is not None else float("nan")
    above = np.nonzero((np.arange(len(w) - 1) > (k if k is not None else -1))
                       & ((phase[:-1] + 180.0) * (phase[1:] + 180.0) <= 0))[0]
    gm = float(-20 * np.log10(mag[above[0]])) if len(above) else float("inf")
    closed = ct.feedback(loop_tf, 1)
    cl = np.abs(closed(np.exp(1j * w * dt)))
    below = np.nonzero(cl < 1.0 / math.sqrt(2))[0]
    bandwidth = float(w[below[0]]) if len(below) else float("nan")
    stable = bool(np.all(np.abs(ct.poles(closed)) < 1.0))
    return {"gain_margin_dB": gm, "phase_margin_deg": pm, "crossover_rad_s": wc,
            "bandwidth_rad_s": bandwidth, "stable": stable}


def design(params: dict, loop: str, dt: float = 1e-3, pm_min: float = 45.0, gm_min: float = 6.0) -> dict:
    """Largest-bandwidth PID of the :func:`pid_for_bandwidth` family meeting the margins.

    Scans the target crossover over a logarithmic grid up to a tenth of the
    Nyquist frequency (pi / (10 dt), 314 rad/s at 1 ms): the linear model
    leaves out the worm and pinion modes above Nyquist (7000-19000 rad/s),
    which a faster loop would alias.  Returns the gains, the margins and the
    number of designs evaluated.
    """
    model = two_mass_model(params)
    best = None
    grid = np.logspace(0, math.log10(0.1 * math.pi / dt), 60)
    for omega_c in grid:
        gains = pid_for_bandwidth(model, float(omega_c))
        m = margins(model, gains, dt, loop)
        if m["stable"] and m["phase_margin_deg"] >= pm_min and m["gain_margin_dB"] >= gm_min:
            best = (gains, m, float(omega_c))
    if best is None:
        raise ValueError("no PID of the family meets the margins")
    gains, m, omega_c = best
    return {"gains": gains, "margins": m, "target_crossover_rad_s": omega_c, "model": model,
            "designs_evaluated": len(grid)}
