"""The controller's tests do not step the plant: run them once, not once per plant kernel."""
import pytest


@pytest.fixture(autouse=True)
def physics_kernel():
    """Overrides the parent folder's kernel parametrisation: the controller has its own C twin."""
    yield "python"
