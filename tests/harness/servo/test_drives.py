"""Named drives (harness/servo/drives.py): equal-gap variants, their preload, and the 0.2 alias."""
import pytest

from double_worm_drive.model import DriveModel
from harness.experiments.matrix import MATRIX_DRIVES
from harness.servo.drives import ALIASES, FAMILIES, GAPS, drive_plant, make_config


def test_the_matrix_compares_every_drive_at_the_same_gaps():
    for family in FAMILIES:
        for suffix, gap in GAPS.items():
            name = f"{family}-{suffix}"
            assert name in MATRIX_DRIVES, name
            assert drive_plant(name)["mesh.backlash"] == gap
    assert not set(ALIASES) & set(MATRIX_DRIVES)  # an alias is not a second row


@pytest.mark.parametrize("family", ["double", "double-ff"])
def test_gap_variants_keep_the_default_gear_mesh_preload(family):
    """The closed-form assembly force (thread friction neglected, ~0.3 %) against the Newton assembly."""
    reference = DriveModel(drive_plant(family)).outputs()["meshA.force"]
    for suffix in GAPS:
        plant = drive_plant(f"{family}-{suffix}")
        mesh_force = DriveModel(plant).outputs()["meshA.force"]
        assert mesh_force == pytest.approx(reference, rel=5e-3), (suffix, plant["preload.assemblyForce"])


def test_an_explicit_assembly_force_is_kept():
    plant = drive_plant("double-b5", overrides={"preload.assemblyForce": 1500.0})
    assert plant["preload.assemblyForce"] == 1500.0


def test_the_0_2_name_ebias_is_the_gapless_bias_drive():
    assert drive_plant("ebias") == drive_plant("ebias-b0")
    assert make_config("ebias", "semi", controller="pid").law == make_config("ebias-b0", "semi", controller="pid").law


def test_gap_variants_share_one_design_which_equals_a_fresh_one(monkeypatch):
    """The gap and the assembly force do not enter the two-mass design model, so one design serves them all."""
    from harness.servo import drives
    from harness.servo.design import design

    calls = []
    real = drives._designed
    monkeypatch.setattr(drives, "_SEEDED", {})
    monkeypatch.setattr(drives, "_BY_MODEL", {})
    monkeypatch.setattr(drives, "_designed", lambda *key: calls.append(key) or real(*key))
    gains = [make_config(name, "semi", controller="pid").gains for name in ("double", "double-b0", "double-b20", "double-ff-b5")]
    assert len(calls) == 1 and all(g == gains[0] for g in gains)
    assert gains[0] == design(drive_plant("double-b20"), "semi")["gains"]
