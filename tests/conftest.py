"""Shared fixtures: the pure model is imported from fmu_src/, the FMU is built once per session."""
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "fmu_src"))
sys.path.insert(0, str(ROOT))


@pytest.fixture(scope="session")
def plant_fmu(tmp_path_factory):
    """Path of a freshly built DoubleWormDrive.fmu (built by build_fmu.build_plant)."""
    import build_fmu

    return build_fmu.build_plant(tmp_path_factory.mktemp("dist"))


@pytest.fixture(scope="session")
def controller_fmu(tmp_path_factory):
    """Path of a freshly built PositionController.fmu."""
    import build_fmu

    return build_fmu.build_controller(tmp_path_factory.mktemp("dist-controller"))


@pytest.fixture(scope="session")
def loop_ssp(plant_fmu, controller_fmu):
    """RotaryTableLoop.ssp built from the session's plant and controller FMUs."""
    import build_fmu

    return build_fmu.build_ssp(controller_fmu.parent, plant_fmu, controller_fmu)
