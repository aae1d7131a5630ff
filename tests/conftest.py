from pathlib import Path

import pytest

from lift_drake.parameters import LiftParameters

PROJECT_ROOT = Path(__file__).resolve().parent.parent
"""The source checkout the tests run in (its scripts/ and data folders)."""
SHARED_GROUPS = {"test_campaign": "campaign", "test_report": "campaign"}
"""Test modules that share a session fixture (the short campaign) run in
one worker: with pytest-xdist each worker computes its own."""


LONGEST_FIRST = ("test_drive_contract", "test_tuning", "campaign",
                 "test_stages_3d", "test_runs", "test_loads")
"""The groups that take longest (160, 120, 60, 60, 55 and 45 s of one
core in a run of 1060 s), handed out first: pytest-xdist gives the
workers groups in the order of the tests, and a long one started last
leaves the other cores idle until it ends. Only the order changes."""


def _group(item) -> str:
    module = item.module.__name__.rsplit(".", 1)[-1]
    return SHARED_GROUPS.get(module, module)


def pytest_collection_modifyitems(config, items):
    """A pytest-xdist group per test module (``--dist loadgroup``): a
    module's fixtures are computed once, in the worker that runs it, and
    the modules of ``SHARED_GROUPS`` share one worker; the groups of
    ``LONGEST_FIRST`` come first, each in its own order."""
    rank = {group: k for k, group in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(_group(item), len(rank)))
    for item in items:
        item.add_marker(pytest.mark.xdist_group(_group(item)))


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


def _rest_drift(scenario, height: float, excess: float,
                duration: float = 1.0) -> float:
    """|q(duration) - q(0)| of the actuated coordinate of the scenario's
    model alone, from rest at ``height`` under the constant force eq. 39
    + ``excess`` (positive: less push, it sinks)."""
    from pydrake.systems.analysis import Simulator

    from lift_drake.design import equilibrium_force_at_height
    from lift_drake.models import make_model

    model = make_model(scenario.validate())
    context = model.CreateDefaultContext()
    model.SetLiftParameters(context, scenario.lift)
    model.SetRestState(context, height)
    force = equilibrium_force_at_height(scenario.lift, height) + excess
    model.GetInputPort("control_force").FixValue(context, [force])
    start = model.GetOutputPort("actuator_state").Eval(context)[0]
    Simulator(model, context).AdvanceTo(duration)
    return abs(model.GetOutputPort("actuator_state").Eval(context)[0]
               - start)


@pytest.fixture
def rest_drift():
    """``drift(scenario, height, excess, duration=1.0)``: how far the
    actuated coordinate moves from rest under eq. 39's force + excess (the
    friction dead band's check)."""
    return _rest_drift
