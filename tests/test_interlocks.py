"""The safety functions in a run (``lift_drake.interlocks``): the load
sensing blocks motion when it trips at rest, the tilt cutout stops a
raise once the chassis tilts past its limit."""

import numpy as np
import pytest

from lift_drake.errors import UserError
from lift_drake.scenario import load_scenario
from lift_drake.simulation import simulate


def tracked(slope=None, **cutouts):
    """B1's lift raised 0.3 -> 1.0 m in 3 s by the tracking controller's
    S-curve; on the default chassis across a lateral ``slope`` (deg) when
    given, else on the welded base."""
    scenario = load_scenario("B1")
    scenario.controller = "tracking"
    scenario.duration = 3.0
    if slope is not None:
        scenario.stability.on_wheels = True
        scenario.stability.slope_lateral = slope
        scenario.stability.wind.speed = 0.0
        scenario.stability.manual_force = 0.0
    for name, value in cutouts.items():
        setattr(scenario.stability, name, value)
    return scenario.validate()


@pytest.mark.parametrize("threshold, moves", [(1900.0, False),
                                              (2100.0, True)])
def test_the_load_sensing_blocks_motion_when_it_trips_at_rest(threshold,
                                                              moves):
    """2000 kg on the platform: the estimate from the holding force at
    rest is the payload (no friction in B1: eq. 39 inverted exactly, to
    1e-6 kg in the event's five digits), so a 1900 kg threshold trips and
    the platform stays at h_0 (within 1 mm: the PD's stiffness against
    the start's transient), a 2100 kg one does not and the raise reaches
    the top (within the tracking error, 1 mm)."""
    result = simulate(tracked(load_cutout=threshold))
    h = result.signal("lift_state")[:, 2]
    if moves:
        assert result.events == []
        assert h[-1] == pytest.approx(1.0, abs=1e-3)
    else:
        [event] = result.events
        assert event.startswith("t = 0 s: the load sensing tripped at rest "
                                "(estimate 2000 kg")
        assert np.abs(h - 0.3).max() < 1e-3


def test_the_tilt_cutout_stops_a_raise_past_its_limit():
    """On a 20 deg lateral slope the chassis tilts 20.73 deg at rest on
    its tyres and 21.33 deg at the top, as the raise moves the centre of
    gravity up and downhill. A 21.2 deg cutout lets the raise start,
    stops it at the reading that passes the limit, and the platform then
    holds still below the top (its last second within 1 mm)."""
    free = simulate(tracked(20.0))
    tilt = np.degrees(free.signal("chassis_tilt")[:, 0])
    assert tilt[0] < 21.2 < tilt.max()
    result = simulate(tracked(20.0, tilt_cutout=21.2))
    [event] = result.events
    assert "passed the tilt cutout 21.2 deg: motion held" in event
    held_at = float(event.split(" s:")[0].removeprefix("t = "))
    h = result.signal("lift_state")[:, 2]
    assert 0 < held_at < 3.0 and h[-1] < 0.99
    last = result.time >= result.time[-1] - 1.0
    assert np.ptp(h[last]) < 1e-3


def test_a_cutout_needs_a_plan_and_the_tilt_cutout_wheels():
    scenario = load_scenario("B1")
    scenario.stability.load_cutout = 2100.0
    with pytest.raises(UserError, match="load_cutout is invalid with "
                       "controller 'feedforward_feedback'.*use tracking"):
        scenario.validate()
    scenario = tracked(tilt_cutout=None)
    scenario.stability.tilt_cutout = 5.0
    with pytest.raises(UserError, match="tilt_cutout is invalid without "
                       "stability.on_wheels"):
        scenario.validate()
    scenario.stability.tilt_cutout = -1.0
    with pytest.raises(UserError, match="tilt_cutout = -1.0 is invalid"):
        scenario.validate()
