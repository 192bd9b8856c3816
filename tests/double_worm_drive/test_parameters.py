"""Parameter table, presets and validation (fmu_src/double_worm_drive/parameters.py)."""
import math

import pytest

from double_worm_drive.parameters import PARAMETERS, SPECS, defaults, validate, value_text
from double_worm_drive.presets import PRESETS, contact_ratio, iso6336_mesh_stiffness


def test_every_parameter_is_documented_and_its_default_valid():
    for spec in PARAMETERS:
        assert spec.description, spec.name
        assert spec.kind in ("Real", "Integer", "Boolean", "String")
        spec.check(spec.default)
    assert len(SPECS) == len(PARAMETERS), "duplicate parameter names"


@pytest.mark.parametrize("name, value", [
    ("gear.pinionInertia", 0.0), ("gear.pinionInertia", -1.0), ("table.inertia", float("nan")),
    ("mesh.backlash", -1e-6), ("mesh.dampingRatio", -0.1), ("worm.ratio", 0.5),
    ("worm.leadAngle", 0.0), ("worm.leadAngle", math.radians(45)), ("worm.frictionCoefficient", -0.01),
    ("worm.meshStiffness", 0.0), ("drive.mode", 2), ("preset", "nonsense"), ("gear.pinionTeeth", 2.5),
])
def test_out_of_range_values_are_rejected_with_name_value_and_range(name, value):
    with pytest.raises(ValueError) as info:
        validate({name: value})
    msg = str(info.value)
    assert name in msg and "allowed" in msg and value_text(value) in msg


def test_unknown_parameter_is_rejected():
    with pytest.raises(ValueError, match="unknown parameter"):
        validate({"mesh.stifness": 1.0})


def test_cross_parameter_rules():
    with pytest.raises(ValueError, match="worm.staticFrictionCoefficient"):
        validate({"worm.frictionCoefficient": 0.1, "worm.staticFrictionCoefficient": 0.05})
    with pytest.raises(ValueError, match="table.staticTorque"):
        validate({"table.coulombTorque": 5.0, "table.staticTorque": 1.0})
    with pytest.raises(ValueError, match="preload.assemblyForce"):
        validate({"worm.rigid": True})
    validate({"worm.rigid": True, "preload.assemblyForce": 0.0})


def test_paper_preset_reproduces_table_2_derived_values():
    """Paper Table 2: m_e = 5.150 kg, F_m = 5128 N, omega_0 = 1393.466 rad/s (I1 = 3.255e-2, I2 = 46.101)."""
    pre = PRESETS["paper"](defaults())
    r1, r2 = pre["pinion_radius"], pre["wheel_radius"]
    I1, I2 = 3.255e-2, 46.101
    m_e = I1 * I2 / (I1 * r2 ** 2 + I2 * r1 ** 2)
    assert round(m_e, 3) == 5.150
    assert round(400.0 / r1) == 5128
    assert round(math.sqrt(pre["mean_stiffness"] / m_e), 3) == 1393.466
    # r1 is the tip radius of the 24-tooth module-6 gear (m z / 2 + m = 78 mm)
    assert r1 == pytest.approx(0.078, rel=1e-3)
    # r2 lies between the pitch (576 mm) and tip (582 mm) radii of the 192-tooth gear
    assert 0.576 < r2 < 0.582


def test_iso6336_estimate_matches_the_reference_note():
    """ISO 6336-1:2019 method B (clause 9): c' ~ 14 N/(mm.um), c_gamma_alpha ~ 20, k ~ 1.6e9 N/m at 80 mm; k_n/k_m ~ 0.3."""
    eps = contact_ratio(6e-3, 24, 192, math.radians(20))
    assert 1.5 < eps < 1.9  # standard 20 deg spur pairs have eps_alpha ~ 1.6-1.8
    k_m, ratio = iso6336_mesh_stiffness(24, 192, 0.080, eps)
    assert k_m == pytest.approx(1.6e9, rel=0.15)
    assert ratio == pytest.approx(0.3, abs=0.1)


def test_docs_list_every_parameter_and_signal():
    """docs/model.md documents every FMI variable with its unit (docs must not rot)."""
    from pathlib import Path

    from double_worm_drive.signals import CALCULATED, INPUTS, OUTPUTS
    text = (Path(__file__).resolve().parents[2] / "docs" / "model.md").read_text()
    for spec in PARAMETERS:
        assert f"| `{spec.name}` | {spec.kind} | {spec.unit or '1'} |" in text, spec.name
    for sig in INPUTS + OUTPUTS + CALCULATED:
        assert f"| `{sig.name}` | {sig.kind} | {sig.unit or '1'} |" in text, sig.name


def test_default_gap_is_half_the_minimum_backlash_of_iso_tr_10064_2():
    """ISO/TR 10064-2:1996, eq. for j_bn,min of industrial drives: 2/3 (0.06 + 0.0005 a + 0.03 m_n) mm.

    a is the centre distance m (z1 + z2) / 2 of the default gear pair and m_n
    its module, both in mm; ``mesh.backlash`` is the half-gap, so b = j_bn / 2.
    """
    d = defaults()
    m_n = d["gear.module"] * 1e3
    a = m_n * (d["gear.pinionTeeth"] + d["gear.wheelTeeth"]) / 2
    j_bn_min = 2 / 3 * (0.06 + 0.0005 * a + 0.03 * m_n) * 1e-3
    assert d["mesh.backlash"] == pytest.approx(j_bn_min / 2, rel=2e-3)


def test_default_preload_closes_the_default_gap_with_margin():
    """The assembly force exceeds the gap-closing force (preload.gap_closing_force) and the drive assembles closed."""
    from double_worm_drive.model import DriveModel
    from double_worm_drive.preload import gap_closing_force

    d = defaults()
    model = DriveModel({})
    closing = gap_closing_force(model.constants, d["preload.stiffness"], d["mesh.backlash"])
    assert d["preload.assemblyForce"] > 1.5 * closing
    out = model.outputs()
    assert out["meshA.contact"] == 1 and out["meshB.contact"] == -1
