"""Every physics test here runs twice: on the Python kernel and on the compiled C kernel.

The compiled kernel is built once per session into a temporary folder
(``harness.fmu_build.toolchain.build_kernel``) and set as
``DriveModel.default_kernel`` for the ``compiled`` run.
"""
import os

import pytest

from double_worm_drive.model import DriveModel


def examples(ci: int) -> int:
    """Hypothesis draws of a property test: ``ci`` in CI, or ``DWD_HYPOTHESIS_EXAMPLES`` when set (the long run,
    for example ``DWD_HYPOTHESIS_EXAMPLES=1000``; README "Testing")."""
    return int(os.environ.get("DWD_HYPOTHESIS_EXAMPLES", ci))


@pytest.fixture(scope="session")
def compiled_kernel(tmp_path_factory):
    from double_worm_drive.compiled import load_kernel
    from harness.fmu_build.toolchain import build_kernel

    return load_kernel(build_kernel(tmp_path_factory.mktemp("kernel")))


@pytest.fixture(autouse=True, params=["python", "compiled"])
def physics_kernel(request):
    """The kernel this run of the test uses; DriveModel() picks it up by default."""
    if request.param == "compiled":
        DriveModel.default_kernel = request.getfixturevalue("compiled_kernel")
    try:
        yield request.param
    finally:
        DriveModel.default_kernel = None
