"""The FMU's public inputs, outputs and calculated parameters: names, units, meanings.

These names are a released interface: keep them.  Parameters are declared in
``parameters.PARAMETERS``.  Pure standard library.
"""
from __future__ import annotations

from dataclasses import dataclass

from .elements import self_locking, worm_efficiencies


@dataclass(frozen=True)
class Signal:
    """An FMI input, output or calculated parameter."""

    name: str
    kind: str  # "Real", "Integer" or "Boolean"
    unit: str
    description: str


INPUTS: tuple[Signal, ...] = (
    Signal("motorA.torque", "Real", "N.m", "Torque of motor A on worm A (positive drives the table positive)."),
    Signal("motorB.torque", "Real", "N.m", "Torque of motor B on worm B (positive drives the table positive)."),
    Signal("table.loadTorque", "Real", "N.m", "External torque on the table, positive in the positive sense."),
)

OUTPUTS: tuple[Signal, ...] = (
    Signal("table.angle", "Real", "rad", "Table (large gear) angle theta_2."),
    Signal("table.speed", "Real", "rad/s", "Table angular speed."),
    Signal("motorA.angle", "Real", "rad", "Motor A (worm A) angle."),
    Signal("motorB.angle", "Real", "rad", "Motor B (worm B) angle; 0 in drive.mode 0."),
    Signal("motorA.speed", "Real", "rad/s", "Motor A speed."),
    Signal("motorB.speed", "Real", "rad/s", "Motor B speed; 0 in drive.mode 0."),
    Signal("meshA.te", "Real", "m", "Dynamic transmission error r1 theta_1 - r2 theta_2 of gear mesh A along the line of action."),
    Signal("meshB.te", "Real", "m", "Dynamic transmission error r3 theta_3 - r2 theta_2 of gear mesh B."),
    Signal("drive.te", "Real", "rad", "Table angle minus the table angle implied by motor A through the total ratio."),
    Signal("meshA.force", "Real", "N", "Contact force of gear mesh A along the line of action (+ pushes the table positive)."),
    Signal("meshB.force", "Real", "N", "Contact force of gear mesh B along the line of action (+ pushes the table positive)."),
    Signal("meshA.contact", "Integer", "", "Gear mesh A: +1 flank that drives the table positive, 0 in the gap, -1 the other flank."),
    Signal("meshB.contact", "Integer", "", "Gear mesh B: +1 flank that drives the table positive, 0 in the gap, -1 the other flank."),
    Signal("preload.force", "Real", "N", "Axial preload spring force pushing the worms apart (0 without preload)."),
    Signal("wormA.force", "Real", "N", "Worm A - wheel A mesh force along the wheel tangent."),
    Signal("wormB.force", "Real", "N", "Worm B - wheel B mesh force along the wheel tangent."),
    Signal("wormA.frictionForce", "Real", "N", "Friction force of the worm A mesh along the thread."),
    Signal("wormB.frictionForce", "Real", "N", "Friction force of the worm B mesh along the thread."),
    Signal("wormA.contact", "Integer", "", "Worm mesh A contact state (+1, 0, -1)."),
    Signal("wormB.contact", "Integer", "", "Worm mesh B contact state (+1, 0, -1)."),
    Signal("table.frictionTorque", "Real", "N.m", "Table bearing friction torque (opposes positive motion when positive)."),
    Signal("system.energy", "Real", "J", "Kinetic plus elastic energy of the drive relative to its start "
           "state (the preloaded assembly at rest): 0 at rest after initialization."),
)

CALCULATED: tuple[Signal, ...] = (
    Signal("gear.pinionRadius", "Real", "m", "Small-gear radius r1 = r3 along the line of action used by the preset."),
    Signal("gear.wheelRadius", "Real", "m", "Large-gear radius r2 along the line of action used by the preset."),
    Signal("mesh.meanStiffness", "Real", "N/m", "Mean gear mesh stiffness k_m used by the preset."),
    Signal("mesh.stiffnessAmplitude", "Real", "N/m", "Stiffness fluctuation amplitude k_n."),
    Signal("mesh.equivalentMass", "Real", "kg", "Equivalent mass m_e = 1 / (r1^2/I1 + r2^2/I2) of one gear mesh."),
    Signal("mesh.damping", "Real", "N.s/m", "Mesh damping coefficient c = 2 zeta sqrt(k_m m_e)."),
    Signal("worm.pitchRadius", "Real", "m", "Worm pitch radius r_wh / (i_w tan lambda)."),
    Signal("worm.forwardEfficiency", "Real", "1", "Worm-drives-wheel efficiency (cos a_n - mu tan l) / (cos a_n + mu cot l)."),
    Signal("worm.backDriveEfficiency", "Real", "1", "Wheel-drives-worm efficiency (cos a_n - mu cot l) / (cos a_n + mu tan l); <= 0 self-locks."),
    Signal("worm.selfLocking", "Boolean", "", "True when tan(lambda) <= mu_s / cos(alpha_n): the worm holds a static load."),
    Signal("drive.totalRatio", "Real", "1", "Motor angle per table angle, i_w r2 / r1."),
    Signal("solver.step", "Real", "s", "Internal RK4 step in use."),
    Signal("solver.omegaMax", "Real", "rad/s", "Highest natural frequency of the linearised model (step rule input)."),
    Signal("solver.kernelInUse", "String", "", "Stepping kernel in use: 'compiled' or 'python' (see solver.kernel)."),
)


def calculated_values(model) -> dict:
    """Values of :data:`CALCULATED` for a :class:`~.model.DriveModel`."""
    k = model.constants
    eta_f, eta_b = worm_efficiencies(k.lam, k.mu, k.alpha_n)
    return {
        "gear.pinionRadius": k.r1,
        "gear.wheelRadius": k.r2,
        "mesh.meanStiffness": k.k_m,
        "mesh.stiffnessAmplitude": k.k_n,
        "mesh.equivalentMass": k.m_e,
        "mesh.damping": k.c_mesh,
        "worm.pitchRadius": k.r_w,
        "worm.forwardEfficiency": eta_f,
        "worm.backDriveEfficiency": eta_b,
        "worm.selfLocking": self_locking(k.lam, k.mu_s, k.alpha_n),
        "drive.totalRatio": model.total_ratio,
        "solver.step": model.h,
        "solver.omegaMax": model.omega_max,
        "solver.kernelInUse": model.kernel,
    }
