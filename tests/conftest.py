from pathlib import Path

import pytest

from lift_drake.parameters import LiftParameters

PROJECT_ROOT = Path(__file__).resolve().parent.parent
"""The source checkout the tests run in (its scripts/ and data folders)."""


@pytest.fixture
def paper():
    """The paper's parameters (Tables 1-3)."""
    return LiftParameters()


@pytest.fixture(scope="session")
def campaign(tmp_path_factory):
    """A short campaign (every run 0.4 s) and what it printed: (output
    folder, CampaignResults, messages)."""
    from lift_drake.campaign import run_campaign

    out = tmp_path_factory.mktemp("campaign") / "out"
    messages = []
    results = run_campaign(out, duration=0.4, progress=messages.append)
    return out, results, messages
