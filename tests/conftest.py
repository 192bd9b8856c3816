"""Shared fixtures: the FMUs are built once per session from the installed physics package."""
import pytest


@pytest.fixture(scope="session")
def plant_fmu(tmp_path_factory):
    """Path of a freshly built DoubleWormDrive.fmu (``harness.cosim.build.build_plant``)."""
    from harness.cosim.build import build_plant

    return build_plant(tmp_path_factory.mktemp("dist"))


@pytest.fixture(scope="session")
def controller_fmu(tmp_path_factory):
    """Path of a freshly built PositionController.fmu."""
    from harness.cosim.build import build_controller

    return build_controller(tmp_path_factory.mktemp("dist-controller"))


@pytest.fixture(scope="session")
def loop_ssp(plant_fmu, controller_fmu):
    """RotaryTableLoop.ssp built from the session's plant and controller FMUs."""
    from harness.cosim.build import build_ssp

    return build_ssp(controller_fmu.parent, plant_fmu, controller_fmu)
