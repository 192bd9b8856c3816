"""The FMU's public inputs, outputs and calculated parameters: names, units, meanings.

These names are a released interface: keep them.  Parameters are declared in
``parameters.PARAMETERS``; every entry is a :class:`~.variables.Variable`, the
record of both FMUs' variables (with its display unit, and the contact states'
range).  :data:`VARIABLES` is the whole plant FMU in value-reference order.
Pure standard library.
"""
from __future__ import annotations

from .elements import self_locking, worm_efficiencies
from .parameters import PARAMETERS
from .variables import Variable


def _input(name, unit, description):
    return Variable(name, "Real", 0.0, unit, description=description, causality="input")


def _output(name, kind, unit, description, **extra):
    return Variable(name, kind, None, unit, description=description, causality="output", **extra)


def _calculated(name, kind, unit, description):
    return Variable(name, kind, None, unit, description=description, causality="calculatedParameter")


#: A contact state's range: +1 one flank, 0 in the gap, -1 the other flank.
_CONTACT = dict(low=-1, high=1)

INPUTS: tuple[Variable, ...] = (
    _input("motorA.torque", "N.m", "Torque of motor A on worm A (positive drives the table positive)."),
    _input("motorB.torque", "N.m", "Torque of motor B on worm B (positive drives the table positive)."),
    _input("table.loadTorque", "N.m", "External torque on the table, positive in the positive sense."),
)

OUTPUTS: tuple[Variable, ...] = (
    _output("table.angle", "Real", "rad", "Table (large gear) angle theta_2.", display_unit="deg"),
    _output("table.speed", "Real", "rad/s", "Table angular speed.", display_unit="rpm"),
    _output("motorA.angle", "Real", "rad", "Motor A (worm A) angle.", display_unit="deg"),
    _output("motorB.angle", "Real", "rad", "Motor B (worm B) angle; 0 in drive.mode 0.", display_unit="deg"),
    _output("motorA.speed", "Real", "rad/s", "Motor A speed.", display_unit="rpm"),
    _output("motorB.speed", "Real", "rad/s", "Motor B speed; 0 in drive.mode 0.", display_unit="rpm"),
    _output("meshA.te", "Real", "m", "Dynamic transmission error r1 theta_1 - r2 theta_2 of gear mesh A along the line of action.", display_unit="um"),
    _output("meshB.te", "Real", "m", "Dynamic transmission error r3 theta_3 - r2 theta_2 of gear mesh B.", display_unit="um"),
    _output("drive.te", "Real", "rad", "Table angle minus the table angle implied by motor A through the total ratio.", display_unit="arcsec"),
    _output("meshA.force", "Real", "N", "Contact force of gear mesh A along the line of action (+ pushes the table positive)."),
    _output("meshB.force", "Real", "N", "Contact force of gear mesh B along the line of action (+ pushes the table positive)."),
    _output("meshA.contact", "Integer", "", "Gear mesh A: +1 flank that drives the table positive, 0 in the gap, -1 the other flank.", **_CONTACT),
    _output("meshB.contact", "Integer", "", "Gear mesh B: +1 flank that drives the table positive, 0 in the gap, -1 the other flank.", **_CONTACT),
    _output("preload.force", "Real", "N", "Axial preload spring force pushing the worms apart (0 without preload)."),
    _output("wormA.force", "Real", "N", "Worm A - wheel A mesh force along the wheel tangent."),
    _output("wormB.force", "Real", "N", "Worm B - wheel B mesh force along the wheel tangent."),
    _output("wormA.frictionForce", "Real", "N", "Friction force of the worm A mesh along the thread."),
    _output("wormB.frictionForce", "Real", "N", "Friction force of the worm B mesh along the thread."),
    _output("wormA.contact", "Integer", "", "Worm mesh A contact state (+1, 0, -1).", **_CONTACT),
    _output("wormB.contact", "Integer", "", "Worm mesh B contact state (+1, 0, -1).", **_CONTACT),
    _output("table.frictionTorque", "Real", "N.m", "Table bearing friction torque (opposes positive motion when positive)."),
    _output("system.energy", "Real", "J", "Kinetic plus elastic energy of the drive relative to its start "
           "state (the preloaded assembly at rest): 0 at rest after initialization."),
)

CALCULATED: tuple[Variable, ...] = (
    _calculated("gear.pinionRadius", "Real", "m", "Small-gear radius r1 = r3 along the line of action used by the preset."),
    _calculated("gear.wheelRadius", "Real", "m", "Large-gear radius r2 along the line of action used by the preset."),
    _calculated("mesh.meanStiffness", "Real", "N/m", "Mean gear mesh stiffness k_m used by the preset."),
    _calculated("mesh.stiffnessAmplitude", "Real", "N/m", "Stiffness fluctuation amplitude k_n."),
    _calculated("mesh.equivalentMass", "Real", "kg", "Equivalent mass m_e = 1 / (r1^2/I1 + r2^2/I2) of one gear mesh."),
    _calculated("mesh.damping", "Real", "N.s/m", "Mesh damping coefficient c = 2 zeta sqrt(k_m m_e)."),
    _calculated("worm.pitchRadius", "Real", "m", "Worm pitch radius r_wh / (i_w tan lambda)."),
    _calculated("worm.forwardEfficiency", "Real", "1", "Worm-drives-wheel efficiency (cos a_n - mu tan l) / (cos a_n + mu cot l)."),
    _calculated("worm.backDriveEfficiency", "Real", "1", "Wheel-drives-worm efficiency (cos a_n - mu cot l) / (cos a_n + mu tan l); <= 0 self-locks."),
    _calculated("worm.selfLocking", "Boolean", "", "True when tan(lambda) <= mu_s / cos(alpha_n): the worm holds a static load."),
    _calculated("drive.totalRatio", "Real", "1", "Motor angle per table angle, i_w r2 / r1."),
    _calculated("solver.step", "Real", "s", "Internal RK4 step in use."),
    _calculated("solver.omegaMax", "Real", "rad/s", "Highest natural frequency of the linearised model (step rule input)."),
    _calculated("solver.kernelInUse", "String", "", "Stepping kernel in use: 'compiled' or 'python' (see solver.kernel)."),
)

#: Every variable of the plant FMU in value-reference order (pythonfmu's registration order, from 0).
VARIABLES: tuple[Variable, ...] = PARAMETERS + INPUTS + OUTPUTS + CALCULATED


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
