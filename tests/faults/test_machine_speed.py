"""No result depends on the machine's speed: ``tune`` verified its winner
on the SAP plant under a hard-coded 30 s wall budget, so a slow or loaded
machine reported "meets it on the minimal model only" for a design that
meets the specification. There is no wall budget inside the library now;
the user's (``--max-wall``) stops a check, which is then reported as not
checked, never as failing."""

import time as real_time

import pytest

from fault_helpers import scenario_file
from lift_drake.tuning import Evaluation, TuningResult, load_spec, tune

pytestmark = pytest.mark.timing      # rerun beside a load in .ci/run

SPEC = """name: quick
base: A1
motion_time: 3.0
max_acceleration: 0.6
payload_range: [1000.0, 1000.0]
max_evaluations: 5
verify_model: plant
"""


class SlowClock:
    """time.perf_counter of a machine ``factor`` times slower: every
    wall-clock interval the library measures is that much longer."""

    def __init__(self, factor: float):
        self.factor, self.start = factor, real_time.perf_counter()

    def perf_counter(self):
        return self.start + self.factor * (real_time.perf_counter()
                                           - self.start)


def _tune(tmp_path, **kwargs):
    spec, folder = load_spec(scenario_file(tmp_path, SPEC, "quick.yaml"))
    return tune(spec, folder, **kwargs)


def test_tuning_does_not_depend_on_the_machines_speed(tmp_path,
                                                      monkeypatch):
    """The same tuning on this machine and on one 1,000 times slower
    (each SAP check then 'takes' over an hour): the same design, every
    check finished, the same values to the last digit."""
    import lift_drake.simulation as simulation

    here = _tune(tmp_path)
    monkeypatch.setattr(simulation, "time", SlowClock(1000.0))
    slow = _tune(tmp_path)
    assert not here.unchecked and not slow.unchecked
    assert slow.design == here.design
    for model in here.checked:
        for fast, late in zip(here.checked[model], slow.checked[model]):
            assert late.checked and late.failure == fast.failure
            assert late.values == fast.values
    assert slow.verified == here.verified


def test_a_check_stopped_by_the_users_budget_is_not_checked(tmp_path):
    """A 1 ms budget stops every check (each at both ends of the payload
    range) at its first health check: all of them not checked, none
    failed."""
    result = _tune(tmp_path, max_wall=1e-3)
    assert result.unchecked == ["minimal at 1000 kg", "plant at 1000 kg"]
    for evaluations in result.checked.values():
        for e in evaluations:
            assert not e.checked and "--max-wall" in e.failure
    assert not result.verified
    assert result.feasible and "NOT CHECKED on minimal at 1000 kg, plant " \
        "at 1000 kg" in result.to_text()


def test_not_checked_is_never_failing():
    """The verdict and the exit status (``fails_a_check``) of a feasible
    tuning whose plant check the budget stopped."""
    ok = Evaluation(1000.0, {}, {"max_force": 0.5}, checked=True)
    stopped = Evaluation(1000.0, {}, {"max_force": -1e3}, failure="t = 0.05"
                         " s: the wall-clock budget --max-wall ran out",
                         checked=False)
    result = TuningResult(spec=None, design=None, feasible=True,
                          binding="max_force", tuned=[ok],
                          checked={"minimal": [ok], "plant": [stopped]})
    assert not result.fails_a_check and not result.verified
    assert result.unchecked == ["plant at 1000 kg"]
    failing = Evaluation(1000.0, {}, {"max_force": -0.1})
    result.checked["plant"] = [failing]
    assert result.fails_a_check


@pytest.mark.parametrize("name", ["MAX_WALL"])
def test_no_wall_budget_constant_is_left(name):
    import lift_drake.tuning as tuning

    assert not hasattr(tuning, name)
