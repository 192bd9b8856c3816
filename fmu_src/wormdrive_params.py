"""Parameters of the double worm-gear anti-backlash drive: one table, presets, validation.

Pure standard library: this module is shipped inside the FMU.

Every parameter is declared once in :data:`PARAMETERS` with its FMI name,
unit, default, valid range and meaning.  The slave registers FMI variables
from this table, ``build_fmu.py`` writes units and ranges into the
modelDescription from it, and ``docs/model.md`` documents it.  SI units
throughout.

Presets (:data:`PRESETS`) fix the quantities that the two sources disagree
on: the gear radii used along the line of action, the mean mesh stiffness,
the stiffness fluctuation ratio and the static-transmission-error (STE)
amplitudes.  ``preset = "custom"`` takes those from the ``custom.*``
parameters instead.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

DEG = math.pi / 180.0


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

    def check(self, value) -> None:
        """Raise ``ValueError`` naming the parameter, its value and the range."""
        if self.kind == "String":
            ok = isinstance(value, str) and (not self.choices or value in self.choices)
        elif self.kind == "Boolean":
            ok = isinstance(value, bool)
        else:
            try:
                v = float(value)
            except (TypeError, ValueError):
                v = float("nan")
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
            raise ValueError(
                f"parameter {self.name} = {value!r} is out of range; allowed: {self.range_text()}"
            )


def _p(name, kind, default, unit="", low=None, high=None, description="", *,
       low_open=False, high_open=False, choices=()):
    return ParamSpec(name, kind, default, unit, low, high, low_open, high_open, choices, description)


_POS = dict(low=0.0, low_open=True)  # strictly positive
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
    _p("gear.pinionInertia", "Real", 3.255e-2, "kg.m2", description="Inertia I1 = I3 of each small gear.", **_POS),
    _p("table.inertia", "Real", 46.101, "kg.m2",
       description="Inertia I2 of the large gear plus rotary table (and workpiece).", **_POS),
    # --- gear meshes ---------------------------------------------------
    _p("mesh.backlash", "Real", 0.0, "m", low=0.0, high=1e-3,
       description="Half-gap b of both gear meshes along the line of action (dead band 2b)."),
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
    _p("custom.meanStiffness", "Real", 1.6e9, "N/m", description="preset='custom': mean mesh stiffness k_m.", **_POS),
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
    _p("worm.wheelInertia", "Real", 1.7e-3, "kg.m2", low=0.0,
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
    _p("worm.frictionStiffness", "Real", 1e8, "N/m",
       description="Pre-sliding (stick) stiffness of the worm-mesh friction along the thread.", **_POS),
    _p("worm.frictionDampingRatio", "Real", 0.5, "1", low=0.0, high=2.0,
       description="Damping ratio of the stick spring on the worm's sliding-direction mass."),
    _p("worm.meshStiffness", "Real", 1.5e8, "N/m",
       description="Worm-wheel mesh stiffness along the wheel tangent (worm axis).", **_POS),
    _p("worm.meshDampingRatio", "Real", 0.05, "1", low=0.0, high=2.0,
       description="Worm-wheel mesh damping ratio on the mesh's equivalent mass."),
    _p("worm.backlash", "Real", 0.0, "m", low=0.0, high=1e-3,
       description="Half-gap of the worm-wheel mesh along the wheel tangent."),
    _p("worm.axialMass", "Real", 1.5, "kg", description="Axially moving mass of each worm shaft.", **_POS),
    _p("worm.axialStiffness", "Real", 2e7, "N/m",
       description="Axial support stiffness of each worm to the housing.", **_POS),
    _p("worm.axialDampingRatio", "Real", 0.2, "1", low=0.0, high=2.0,
       description="Damping ratio of the axial support on the worm's axial mass."),
    _p("motor.inertia", "Real", 1.5e-3, "kg.m2", description="Motor rotor plus worm inertia, each chain.", **_POS),
    _p("motor.viscousDamping", "Real", 0.0, "N.m.s/rad", low=0.0,
       description="Viscous loss of motor and worm bearings, each chain."),
    # --- preload -------------------------------------------------------
    _p("preload.assemblyForce", "Real", 2000.0, "N", low=0.0, high=1e6,
       description="Assembly force F_0 of the axial preload spring that pushes the worms apart (mode 1)."),
    _p("preload.stiffness", "Real", 2e6, "N/m", low=0.0, high=1e10,
       description="Stiffness k_p of the axial preload spring between the worms."),
    # --- table bearing friction ----------------------------------------
    _p("table.coulombTorque", "Real", 5.0, "N.m", low=0.0, description="Coulomb friction torque of the table bearing."),
    _p("table.staticTorque", "Real", 6.0, "N.m", low=0.0,
       description="Breakaway (static) friction torque of the table bearing (>= Coulomb)."),
    _p("table.stribeckSpeed", "Real", 1e-3, "rad/s", description="Stribeck speed of the table bearing.", **_POS),
    _p("table.viscousDamping", "Real", 2.0, "N.m.s/rad", low=0.0, description="Viscous friction of the table bearing."),
    _p("table.frictionStiffness", "Real", 1e7, "N.m/rad",
       description="Pre-sliding (stick) stiffness of the table bearing friction.", **_POS),
    _p("table.frictionDampingRatio", "Real", 0.5, "1", low=0.0, high=2.0,
       description="Damping ratio of the table stick spring on the table inertia."),
    # --- solver --------------------------------------------------------
    _p("solver.internalStep", "Real", 0.0, "s", low=0.0, high=1e-2,
       description="Internal RK4 step; 0 = automatic rule h = 1 ms / ceil(1 ms * omega_max / 0.2)."),
)

SPECS: dict[str, ParamSpec] = {s.name: s for s in PARAMETERS}


def defaults() -> dict:
    """Default value of every parameter, by FMI name."""
    return {s.name: s.default for s in PARAMETERS}


# ---------------------------------------------------------------------------
# Presets
# ---------------------------------------------------------------------------
def _paper_preset() -> dict:
    """The paper's Table 2 with its derived values m_e, F_m, omega_0.

    The paper gives m_e = 5.150 kg and F_m = 5128 N, not the radii.  F_m =
    T1 / r1 = 400 N.m / r1 gives r1 = 78.0 mm, the *tip* radius of the
    24-tooth module-6 gear (pitch 72 mm, base 67.66 mm).  m_e = I1 I2 /
    (I1 r2^2 + I2 r1^2) = 5.150 kg then fixes r2 = 578.6 mm, between the
    pitch (576 mm) and tip (582 mm) radii of the 192-tooth gear: with the
    pitch radius m_e = 5.1517 kg, which the paper apparently rounded to
    5.15 before computing omega_0.  k_m follows as m_e omega_0^2 = 1.0e7 N/m,
    and f_a = eps_1 / l = 1538.4 with l = 1 um gives eps_1 = 1.5384 mm.
    """
    I1, I2 = 3.255e-2, 46.101
    r1 = 400.0 / 5128.0
    m_e = 5.150
    r2 = math.sqrt(I2 * (1.0 / m_e - r1 * r1 / I1))
    omega0 = 1393.466
    k_m = m_e * omega0 ** 2
    return {
        "pinion_radius": r1,
        "wheel_radius": r2,
        "mean_stiffness": k_m,
        "stiffness_ratio": 0.1,
        "ste_amplitudes": (1538.4e-6, 0.0, 0.0),
    }


def iso6336_mesh_stiffness(z1: int, z2: int, face_width: float, contact_ratio: float) -> tuple[float, float]:
    """Mean mesh stiffness [N/m] and fluctuation ratio k_n/k_m of a spur pair, ISO 6336-1 method B.

    c'_th = 1/q', q' = 0.04723 + 0.15551/z1 + 0.25791/z2 [mm.um/N] (no profile
    shift), c' = c'_th C_M C_R C_B cos(beta) with C_M = 0.8, C_R = C_B = 1,
    beta = 0; c_gamma_alpha = c' (0.75 eps_alpha + 0.25) [N/(mm.um)];
    k = c x b[mm] x 1e3 [N/m].  The fluctuation ratio is the first Fourier
    harmonic of a rectangular single/double-contact wave with single-pair
    stiffness c' and double-pair stiffness 2c', normalised by the mean
    (a derived estimate, see docs/model.md).
    """
    q = 0.04723 + 0.15551 / z1 + 0.25791 / z2
    c_single = 0.8 / q  # N/(mm.um)
    c_mesh = c_single * (0.75 * contact_ratio + 0.25)
    k_mean = c_mesh * face_width * 1e3 * 1e6  # N/(mm.um) * mm -> N/um -> N/m
    # Rectangular wave: double-pair contact for a fraction (eps-1) of the mesh cycle.
    frac_double = min(max(contact_ratio - 1.0, 0.0), 1.0)
    k_first_harmonic = (2.0 / math.pi) * c_single * math.sin(math.pi * frac_double)
    mean_wave = c_single * (1.0 + frac_double)
    ratio = k_first_harmonic / mean_wave
    return k_mean, ratio


def contact_ratio(module: float, z1: int, z2: int, alpha: float) -> float:
    """Transverse contact ratio eps_alpha of a standard spur pair (addendum = module)."""
    r1, r2 = module * z1 / 2, module * z2 / 2
    ra1, ra2 = r1 + module, r2 + module
    rb1, rb2 = r1 * math.cos(alpha), r2 * math.cos(alpha)
    a = r1 + r2
    path = math.sqrt(ra1 ** 2 - rb1 ** 2) + math.sqrt(ra2 ** 2 - rb2 ** 2) - a * math.sin(alpha)
    return path / (math.pi * module * math.cos(alpha))


def _iso6336_preset(values: dict) -> dict:
    m, z1, z2 = values["gear.module"], int(values["gear.pinionTeeth"]), int(values["gear.wheelTeeth"])
    alpha = values["gear.pressureAngle"]
    eps = contact_ratio(m, z1, z2, alpha)
    k_m, k_a = iso6336_mesh_stiffness(z1, z2, values["gear.faceWidth"], eps)
    return {
        "pinion_radius": m * z1 / 2 * math.cos(alpha),
        "wheel_radius": m * z2 / 2 * math.cos(alpha),
        "mean_stiffness": k_m,
        "stiffness_ratio": k_a,
        "ste_amplitudes": (2e-6, 0.8e-6, 0.3e-6),
    }


def _custom_preset(values: dict) -> dict:
    return {
        "pinion_radius": values["custom.pinionRadius"],
        "wheel_radius": values["custom.wheelRadius"],
        "mean_stiffness": values["custom.meanStiffness"],
        "stiffness_ratio": values["custom.stiffnessRatio"],
        "ste_amplitudes": tuple(values[f"custom.ste{n}.amplitude"] for n in (1, 2, 3)),
    }


#: Named presets: each maps the full parameter dict to the preset-governed quantities.
PRESETS = {
    "paper": lambda values: _paper_preset(),
    "iso6336": _iso6336_preset,
    "custom": _custom_preset,
}


def validate(values: dict) -> dict:
    """Check every parameter and the cross-parameter rules; return a full dict.

    Unknown names and out-of-range values raise ``ValueError`` naming the
    parameter, its value and the allowed range.
    """
    full = defaults()
    for name, value in values.items():
        if name not in SPECS:
            raise ValueError(f"unknown parameter {name!r}")
        full[name] = value
    for spec in PARAMETERS:
        spec.check(full[spec.name])
    if full["worm.staticFrictionCoefficient"] < full["worm.frictionCoefficient"]:
        raise ValueError(
            f"parameter worm.staticFrictionCoefficient = {full['worm.staticFrictionCoefficient']!r} "
            f"is below worm.frictionCoefficient = {full['worm.frictionCoefficient']!r}; "
            "allowed: >= worm.frictionCoefficient")
    if full["table.staticTorque"] < full["table.coulombTorque"]:
        raise ValueError(
            f"parameter table.staticTorque = {full['table.staticTorque']!r} is below "
            f"table.coulombTorque = {full['table.coulombTorque']!r}; allowed: >= table.coulombTorque")
    if full["worm.rigid"] and full["drive.mode"] == 1 and full["preload.assemblyForce"] != 0.0:
        raise ValueError(
            f"parameter preload.assemblyForce = {full['preload.assemblyForce']!r} needs the worm's axial "
            "degree of freedom; allowed: 0 when worm.rigid is true")
    return full
