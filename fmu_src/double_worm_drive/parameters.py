"""Parameters of the double worm-gear anti-backlash drive: the one table and its validation.

Pure standard library: this module is shipped inside the FMU.

Every parameter is declared once in :data:`PARAMETERS` with its FMI name,
unit, default, valid range and meaning.  The slave registers FMI variables
from this table, the FMU build writes units and ranges into the
modelDescription from it, and ``docs/model.md`` documents it.  SI units
throughout.

The presets that some of these parameters select live in :mod:`.presets`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

DEG = math.pi / 180.0


def value_text(value) -> str:
    """A value in a message, in the one format that the C twins print too.

    Numbers are ``format(x, '.17g')`` (C's ``%.17g``: 17 significant digits,
    exact for every double; ints print as integers), booleans ``true`` or
    ``false``, anything else its text in single quotes, unescaped.
    """
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return format(value, ".17g")
    return f"'{value}'"


@dataclass(frozen=True)
class ParamSpec:
    """One FMI parameter: name, type, unit, default, valid range, meaning.

    ``low_open``/``high_open`` make a bound exclusive.  ``choices`` lists the
    allowed values of Integer/String parameters.
    """

    name: str
    kind: str  # "Real", "Integer", "Boolean", "String"
    default: object
    unit: str = ""
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    choices: tuple = ()
    description: str = ""

    @property
    def attr(self) -> str:
        """Python attribute name: dots become underscores."""
        return self.name.replace(".", "_")

    def range_text(self) -> str:
        """Human-readable valid range, used in error messages and docs."""
        if self.choices:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        if self.kind == "Boolean":
            return "true or false"
        lo = "-inf" if self.low is None else repr(self.low)
        hi = "inf" if self.high is None else repr(self.high)
        left = "(" if (self.low is None or self.low_open) else "["
        right = ")" if (self.high is None or self.high_open) else "]"
        return f"{left}{lo}, {hi}{right}"

    def rejection(self, value) -> str:
        """The message that refuses ``value``: name, value and allowed range, each with the unit.

        The native setup (c/drive_setup.c) builds the same text from the
        generated table, byte for byte.
        """
        unit = f" {self.unit}" if self.unit else ""
        return f"parameter {self.name} = {value_text(value)}{unit} is out of range; allowed: {self.range_text()}{unit}"

    def check(self, value) -> None:
        """Raise ``ValueError`` naming the parameter, its value and the range."""
        if self.kind == "String":
            ok = isinstance(value, str) and (not self.choices or value in self.choices)
        elif self.kind == "Boolean":
            ok = isinstance(value, bool)
        else:
            # numbers only (a bool counts as 0 or 1): a numeric string is refused, not parsed
            v = float(value) if isinstance(value, (int, float)) else math.nan
            ok = math.isfinite(v)
            if ok and self.kind == "Integer":
                ok = v == int(v)
            if ok and self.choices:
                ok = int(v) in self.choices
            if ok and self.low is not None:
                ok = v > self.low if self.low_open else v >= self.low
            if ok and self.high is not None:
                ok = v < self.high if self.high_open else v <= self.high
        if not ok:
            raise ValueError(self.rejection(value))


def _p(name, kind, default, unit="", low=None, high=None, description="", *,
       low_open=False, high_open=False, choices=()):
    return ParamSpec(name, kind, default, unit, low, high, low_open, high_open, choices, description)


_POS = dict(low=0.0, low_open=True)  # strictly positive
# Upper bounds of stiffnesses and inertias: a few hundred times the stiffest or heaviest part of a machine-tool
# rotary table (ISO 6336-1 mesh stiffness about 2e10 N/m per metre of face width; a 10 t table about 1e4 kg.m2),
# so that a typing error (1e12 for 1e8) is refused by name, not by the step budget (integrator.MAX_STEP_RATE).
_NONNEG = dict(low=0.0)

#: Every parameter of the FMU, in the order it appears in the modelDescription.
PARAMETERS: tuple[ParamSpec, ...] = (
    # --- structure -----------------------------------------------------
    _p("drive.mode", "Integer", 1, choices=(0, 1),
       description="1 = double worm anti-backlash drive (chains A and B, preload); "
                   "0 = conventional single-worm drive (chain A only)."),
    _p("preset", "String", "iso6336", choices=("paper", "iso6336", "custom"),
       description="Source of gear radii, mesh stiffness, stiffness ratio and STE amplitudes: "
                   "'paper' (Table 2 and its derived values), 'iso6336' (ISO 6336-1 estimate "
                   "from the gear geometry), 'custom' (the custom.* parameters)."),
    # --- gear stage (paper Table 2) -----------------------------------
    _p("gear.module", "Real", 6e-3, "m", description="Normal module of the small/large gear pair.", **_POS),
    _p("gear.pinionTeeth", "Integer", 24, low=6, high=400,
       description="Teeth z1 of each small gear; the mesh phase is z1 times the mesh angle."),
    _p("gear.wheelTeeth", "Integer", 192, low=6, high=2000, description="Teeth z2 of the large (table) gear."),
    _p("gear.faceWidth", "Real", 0.080, "m", description="Face width of the gear mesh.", **_POS),
    _p("gear.pressureAngle", "Real", 20 * DEG, "rad", low=0.0, high=45 * DEG, low_open=True, high_open=True,
       description="Transverse pressure angle of the gear pair (base radius = pitch radius x cos)."),
    _p("gear.pinionInertia", "Real", 3.255e-2, "kg.m2", high=1e3, description="Inertia I1 = I3 of each small gear.", **_POS),
    _p("table.inertia", "Real", 46.101, "kg.m2", high=1e6,
       description="Inertia I2 of the large gear plus rotary table (and workpiece).", **_POS),
    # --- gear meshes ---------------------------------------------------
    _p("mesh.backlash", "Real", 188e-6, "m", low=0.0, high=1e-3,
       description="Half-gap b of both gear meshes along the line of action (dead band 2b). Default: half "
                   "the minimum normal backlash of ISO/TR 10064-2, j_bn,min = 2/3 (0.06 + 0.0005 a + 0.03 m_n) mm "
                   "= 0.376 mm for the 648 mm centre distance and module 6."),
    _p("mesh.dampingRatio", "Real", 0.05, "1", low=0.0, high=2.0,
       description="Mesh damping ratio zeta = c / (2 m_e omega_0) (paper Table 1); sets c."),
    _p("mesh.dampingInGap", "Boolean", False,
       description="false: damping acts only in tooth contact and never pulls (MSL ElastoBacklash); "
                   "true: the paper's form, damping c*du/dt also inside the gap."),
    _p("mesh.energyConsistent", "Boolean", True,
       description="true: include the forces from the position dependence of K and the STE "
                   "(conservative, energy-consistent); false: the paper's K(t) form."),
    _p("mesh.stiffnessPhase", "Real", 0.0, "rad", description="Phase phi_n of the stiffness fluctuation."),
    _p("mesh.ste1.phase", "Real", 0.0, "rad", description="Phase of STE harmonic 1."),
    _p("mesh.ste2.phase", "Real", 0.0, "rad", description="Phase of STE harmonic 2."),
    _p("mesh.ste3.phase", "Real", 0.0, "rad", description="Phase of STE harmonic 3."),
    # --- custom preset values -------------------------------------------
    _p("custom.pinionRadius", "Real", 0.06766, "m",
       description="preset='custom': small-gear radius r1 = r3 along the line of action.", **_POS),
    _p("custom.wheelRadius", "Real", 0.54125, "m",
       description="preset='custom': large-gear radius r2 along the line of action.", **_POS),
    _p("custom.meanStiffness", "Real", 1.6e9, "N/m", high=1e11, description="preset='custom': mean mesh stiffness k_m.", **_POS),
    _p("custom.stiffnessRatio", "Real", 0.3, "1", low=0.0, high=1.0, high_open=True,
       description="preset='custom': stiffness fluctuation ratio k_a = k_n/k_m."),
    _p("custom.ste1.amplitude", "Real", 2e-6, "m", low=0.0, high=1e-2, description="preset='custom': STE harmonic 1."),
    _p("custom.ste2.amplitude", "Real", 0.8e-6, "m", low=0.0, high=1e-2, description="preset='custom': STE harmonic 2."),
    _p("custom.ste3.amplitude", "Real", 0.3e-6, "m", low=0.0, high=1e-2, description="preset='custom': STE harmonic 3."),
    # --- worm stages ---------------------------------------------------
    _p("worm.rigid", "Boolean", False,
       description="true: ideal rigid, lossless worm stage (no worm DOFs, no friction, no preload); "
                   "used for the reduction to the paper's single-mesh model."),
    _p("worm.ratio", "Real", 30.0, "1", low=1.0, high=1000.0, low_open=True,
       description="Worm stage ratio i_w = wheel teeth / worm starts."),
    _p("worm.wheelRadius", "Real", 0.045, "m", description="Pitch radius r_wh of the worm wheel.", **_POS),
    _p("worm.wheelInertia", "Real", 1.7e-3, "kg.m2", low=0.0, high=1e2,
       description="Worm-wheel inertia, added to the small gear on the same shaft."),
    _p("worm.leadAngle", "Real", 3 * DEG, "rad", low=0.0, high=45 * DEG, low_open=True, high_open=True,
       description="Lead angle lambda at the worm pitch radius; the worm pitch radius is "
                   "r_wh / (i_w tan lambda)."),
    _p("worm.normalPressureAngle", "Real", 20 * DEG, "rad", low=0.0, high=45 * DEG, high_open=True,
       description="Normal pressure angle alpha_n of the worm thread."),
    _p("worm.frictionCoefficient", "Real", 0.06, "1", low=0.0, high=1.0,
       description="Sliding (Coulomb) friction coefficient mu of the worm mesh; sets the efficiencies."),
    _p("worm.staticFrictionCoefficient", "Real", 0.08, "1", low=0.0, high=1.0,
       description="Static friction coefficient mu_s (>= mu) of the worm mesh; sets self-locking at rest."),
    _p("worm.stribeckVelocity", "Real", 0.01, "m/s", description="Stribeck sliding velocity of the worm mesh.", **_POS),
    _p("worm.frictionStiffness", "Real", 1e8, "N/m", high=1e11,
       description="Pre-sliding (stick) stiffness of the worm-mesh friction along the thread.", **_POS),
    _p("worm.frictionDampingRatio", "Real", 0.5, "1", low=0.0, high=2.0,
       description="Damping ratio of the stick spring on the worm's sliding-direction mass."),
    _p("worm.meshStiffness", "Real", 1.5e8, "N/m", high=1e11,
       description="Worm-wheel mesh stiffness along the wheel tangent (worm axis).", **_POS),
    _p("worm.meshDampingRatio", "Real", 0.05, "1", low=0.0, high=2.0,
       description="Worm-wheel mesh damping ratio on the mesh's equivalent mass."),
    _p("worm.backlash", "Real", 0.0, "m", low=0.0, high=1e-3,
       description="Half-gap of the worm-wheel mesh along the wheel tangent."),
    _p("worm.axialMass", "Real", 1.5, "kg", high=1e4, description="Axially moving mass of each worm shaft.", **_POS),
    _p("worm.axialStiffness", "Real", 2e7, "N/m", high=1e11,
       description="Axial support stiffness of each worm to the housing.", **_POS),
    _p("worm.axialDampingRatio", "Real", 0.2, "1", low=0.0, high=2.0,
       description="Damping ratio of the axial support on the worm's axial mass."),
    _p("motor.inertia", "Real", 1.5e-3, "kg.m2", high=1e2, description="Motor rotor plus worm inertia, each chain.", **_POS),
    _p("motor.viscousDamping", "Real", 0.0, "N.m.s/rad", low=0.0,
       description="Viscous loss of motor and worm bearings, each chain."),
    # --- preload -------------------------------------------------------
    _p("preload.assemblyForce", "Real", 5000.0, "N", low=0.0, high=1e6,
       description="Assembly force F_0 of the axial preload spring that pushes the worms apart (mode 1). "
                   "The default closes the default gear-mesh gap (3.0 kN) and leaves 1.14 kN of gear-mesh preload."),
    _p("preload.stiffness", "Real", 2e6, "N/m", low=0.0, high=1e10,
       description="Stiffness k_p of the axial preload spring between the worms."),
    # --- table bearing friction ----------------------------------------
    _p("table.coulombTorque", "Real", 5.0, "N.m", low=0.0, description="Coulomb friction torque of the table bearing."),
    _p("table.staticTorque", "Real", 6.0, "N.m", low=0.0,
       description="Breakaway (static) friction torque of the table bearing (>= Coulomb)."),
    _p("table.stribeckSpeed", "Real", 1e-3, "rad/s", description="Stribeck speed of the table bearing.", **_POS),
    _p("table.viscousDamping", "Real", 2.0, "N.m.s/rad", low=0.0, description="Viscous friction of the table bearing."),
    _p("table.frictionStiffness", "Real", 1e7, "N.m/rad", high=1e10,
       description="Pre-sliding (stick) stiffness of the table bearing friction.", **_POS),
    _p("table.frictionDampingRatio", "Real", 0.5, "1", low=0.0, high=2.0,
       description="Damping ratio of the table stick spring on the table inertia."),
    # --- solver --------------------------------------------------------
    _p("solver.internalStep", "Real", 0.0, "s", low=0.0, high=1e-2,
       description="Internal RK4 step; 0 = automatic rule h = 1 ms / ceil(1 ms * omega_max / 0.2). "
                   "A step above RK4's stability limit 2 sqrt(2) / omega_max is refused at initialization."),
    _p("solver.kernel", "String", "auto", choices=("auto", "compiled", "python"),
       description="Stepping kernel: 'compiled' the C kernel shipped in the FMU (bit-identical to the Python "
                   "model and much faster; an initialization error if it does not load), 'python' the "
                   "Python model, 'auto' compiled if it loads, else Python with a warning saying why."),
)

SPECS: dict[str, ParamSpec] = {s.name: s for s in PARAMETERS}


def defaults() -> dict:
    """Default value of every parameter, by FMI name."""
    return {s.name: s.default for s in PARAMETERS}


def validate(values: dict) -> dict:
    """Check every parameter and the cross-parameter rules; return a full dict.

    Unknown names and out-of-range values raise ``ValueError`` naming the
    parameter, its value and the allowed range.
    """
    full = defaults()
    for name, value in values.items():
        if name not in SPECS:
            raise ValueError(f"unknown parameter {value_text(name)}")
        full[name] = value
    for spec in PARAMETERS:
        spec.check(full[spec.name])
    if full["worm.staticFrictionCoefficient"] < full["worm.frictionCoefficient"]:
        raise ValueError(
            f"parameter worm.staticFrictionCoefficient = {value_text(full['worm.staticFrictionCoefficient'])} "
            f"is below worm.frictionCoefficient = {value_text(full['worm.frictionCoefficient'])}; "
            "allowed: >= worm.frictionCoefficient")
    if full["table.staticTorque"] < full["table.coulombTorque"]:
        raise ValueError(
            f"parameter table.staticTorque = {value_text(full['table.staticTorque'])} is below "
            f"table.coulombTorque = {value_text(full['table.coulombTorque'])}; allowed: >= table.coulombTorque")
    if full["worm.rigid"] and full["drive.mode"] == 1 and full["preload.assemblyForce"] != 0.0:
        raise ValueError(
            f"parameter preload.assemblyForce = {value_text(full['preload.assemblyForce'])} needs the worm's axial "
            "degree of freedom; allowed: 0 when worm.rigid is true")
    return full
