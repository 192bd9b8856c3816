"""Every physics test here runs twice: on the Python kernel and on the compiled C kernel.

The compiled kernel is built once per session into a temporary folder
(``double_worm_drive.compiled.build_kernel``) and set as
``DriveModel.default_kernel`` for the ``compiled`` run.
"""
import pytest

from double_worm_drive.model import DriveModel


@pytest.fixture(scope="session")
def compiled_kernel(tmp_path_factory):
    from double_worm_drive.compiled import build_kernel, load_kernel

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
