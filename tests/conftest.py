import pytest

from lift_drake.parameters import LiftParameters


@pytest.fixture
def paper():
    """The paper's parameters (Tables 1-3)."""
    return LiftParameters()
