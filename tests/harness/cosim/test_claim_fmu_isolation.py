"""An FMU always runs the code shipped inside it, whatever the host process has imported.

pythonfmu runs the slave in the host's interpreter and imports the shipped
resources by plain module name; a name the host has already imported
resolves to the host's module (pythonfmu issue #228 is the two-FMU case).
The build ships the physics under a content-unique name
(``harness.cosim.build.shipped_names``).  This test process has imported the
harness and ``double_worm_drive`` before it loads any FMU.
"""
import math
import shutil
import sys
from pathlib import Path

import double_worm_drive
import harness.servo.drives  # noqa: F401 - the harness is imported, as in any harness process
from double_worm_drive.integrator import STEP_RULE_BASE, STEP_RULE_FACTOR
from double_worm_drive.model import DriveModel

from harness.cosim.build import build_plant, shipped_names
from harness.cosim.master import Master


def shipped_modules(master: Master) -> list:
    """Modules of this process that came from the resources of ``master``'s FMU.

    They carry the FMU's content tag in their names (``resources/slavemodule.txt``
    names the slave module ``<ModelName>_<tag>``).  A second FMU with the same
    sources shares them: identical code, imported once.
    """
    slave = (master.extracted_dir / "resources" / "slavemodule.txt").read_text().strip()
    tag = slave.rpartition("_")[2]
    return [m for name, m in list(sys.modules.items()) if name == slave or name.split(".")[0].endswith("_" + tag)]


def _modified_package(tmp_path: Path, factor: float) -> Path:
    """A copy of the physics package with another step-rule constant."""
    src = Path(double_worm_drive.__file__).parent
    dst = tmp_path / "double_worm_drive"
    shutil.copytree(src, dst, ignore=shutil.ignore_patterns("__pycache__"))
    integrator = dst / "integrator.py"
    text = integrator.read_text()
    old = f"STEP_RULE_FACTOR = {STEP_RULE_FACTOR!r}"
    assert old in text
    integrator.write_text(text.replace(old, f"STEP_RULE_FACTOR = {factor!r}"))
    return dst


def _solver_step(fmu: Path) -> float:
    with Master(fmu) as master:
        master.run(1e-3, 1e-3)
        step = master.get(["solver.step"])["solver.step"]
        assert shipped_modules(master), "the FMU ran no module from its own resources"
    return step


def test_fmus_built_from_different_sources_each_run_their_own(plant_fmu, tmp_path):
    # the host has the model package loaded and in use
    omega_max = DriveModel().omega_max
    factor = STEP_RULE_FACTOR / 2
    modified = build_plant(tmp_path / "modified", _modified_package(tmp_path, factor))
    # the automatic rule h = STEP_RULE_BASE / ceil(STEP_RULE_BASE omega_max / factor), written out here
    own = STEP_RULE_BASE / math.ceil(STEP_RULE_BASE / (factor / omega_max))
    standard = STEP_RULE_BASE / math.ceil(STEP_RULE_BASE / (STEP_RULE_FACTOR / omega_max))
    assert own < standard
    assert _solver_step(modified) == own
    assert _solver_step(plant_fmu) == standard
    # both loaded side by side in one process, interleaved
    with Master(modified, "modified") as a, Master(plant_fmu, "standard") as b:
        a.run(1e-3, 1e-3)
        b.run(1e-3, 1e-3)
        assert a.get(["solver.step"])["solver.step"] == own
        assert b.get(["solver.step"])["solver.step"] == standard


def test_shipped_names_follow_the_content(tmp_path):
    src = Path(double_worm_drive.__file__).parent
    slave = src / "slaves" / "DoubleWormDrive.py"
    same = shipped_names(src, slave)
    assert same == shipped_names(src, slave)
    assert same[0].startswith("double_worm_drive_") and same[1].startswith("DoubleWormDrive_")
    assert shipped_names(_modified_package(tmp_path, 0.1), slave) != same
