"""Dynamics agreement: the 3D plant against the minimal model under the
same controller (case B1, 10 s), and how the difference shrinks with the
plant's time step."""

import numpy as np
import pytest

from lift_drake.models.plant import default_plant_config
from lift_drake.scenario import load_scenario
from lift_drake.simulation import simulate


@pytest.fixture(scope="module")
def b1_runs():
    b1 = load_scenario("B1")
    runs = {"minimal": simulate(b1.replace(model="minimal"))}
    for dt in (1e-3, 5e-4):
        config = default_plant_config()
        config.time_step = dt
        runs[dt] = simulate(b1.replace(plant=config))
    return runs


def max_dh(run, reference):
    assert np.array_equal(run.time, reference.time)
    return np.abs(run["h"] - reference["h"]).max()


def test_plant_tracks_minimal_model(b1_runs):
    reference = b1_runs["minimal"]
    e_1ms = max_dh(b1_runs[1e-3], reference)
    e_half = max_dh(b1_runs[5e-4], reference)
    # SAP's time stepping is first order: halving the step halves the
    # difference (measured 3.64e-3 m -> 1.81e-3 m) ...
    assert 1.7 < e_1ms / e_half < 2.3
    assert e_1ms < 5e-3
    # ... and the Richardson extrapolation 2 h(dt/2) - h(dt), which removes
    # the first-order term, is within 10 % of e(dt/2) of the minimal model
    # (measured 1.1e-5 m): the two models agree in the limit dt -> 0.
    extrapolated = 2 * b1_runs[5e-4]["h"] - b1_runs[1e-3]["h"]
    assert np.abs(extrapolated - reference["h"]).max() < 0.1 * e_half


def test_constraint_violation_shrinks_with_time_step(b1_runs):
    peak = {dt: b1_runs[dt].constraint_violation.max() for dt in (1e-3, 5e-4)}
    at_rest = {dt: b1_runs[dt].constraint_violation[-1]
               for dt in (1e-3, 5e-4)}
    # SAP's constraint compliance scales with dt^2 (measured ratios 4.0):
    assert peak[1e-3] / peak[5e-4] > 3.0
    assert at_rest[1e-3] / at_rest[5e-4] > 3.0
    # Orders of magnitude expected at 1 ms before the plant was built
    # (2.8e-5 m at the force peak, 3e-6 m at rest), within a factor 3.
    assert peak[1e-3] < 3 * 2.8e-5
    assert at_rest[1e-3] < 3 * 3e-6


def test_platform_stays_level(b1_runs, paper):
    """The platform's tilt is bounded by the compliance: two closure points
    out of place by at most v_max, on a lever arm of at least s_e (between
    the pivots D and B), tilt it by at most 2 v_max / s_e."""
    for dt in (1e-3, 5e-4):
        run = b1_runs[dt]
        bound = 2 * run.constraint_violation.max() / paper.s_e
        assert run.platform_tilt.max() < bound


def test_steady_state(b1_runs, paper):
    for dt in (1e-3, 5e-4):
        error = abs(b1_runs[dt]["h"][-1] - paper.physical.final_height)
        # the constraints' sag at rest (same order as their violation)
        assert error < 2 * b1_runs[dt].constraint_violation[-1]
    assert abs(b1_runs["minimal"]["h"][-1] - 1.0) < 1e-9


def test_parallel_runs_equal_serial_runs():
    from lift_drake.simulation import simulate_many

    scenarios = [load_scenario(name).replace(duration=0.5)
                 for name in ("A1", "B2")]
    serial = simulate_many(scenarios, jobs=1)
    parallel = simulate_many(scenarios, jobs=2)
    for a, b in zip(serial, parallel):
        # Same program, same inputs, another process: identical numbers.
        np.testing.assert_array_equal(a.lift_state, b.lift_state)
        np.testing.assert_array_equal(a.forces, b.forces)


def test_cpp_controller_blocks_give_the_same_run():
    b1 = load_scenario("B1").replace(duration=2.0)
    for model in ("minimal", "plant"):
        leaf = simulate(b1.replace(model=model,
                                   controller_blocks="leaf_systems"))
        primitive = simulate(b1.replace(model=model,
                                        controller_blocks="primitives"))
        default = simulate(b1.replace(model=model))
        # The forces agree to round-off (~1e-8 relative); the motion with
        # them to well below the models' own errors.
        assert np.abs(leaf["h"] - primitive["h"]).max() < 1e-8
        # The default ('auto': on the plant the laws as C++ symbolic
        # systems, on the minimal model the LeafSystems) evaluates the
        # LeafSystems' own arithmetic: the same run, bit for bit (Tables
        # 8-9 unchanged).
        np.testing.assert_array_equal(default.lift_state, leaf.lift_state)


def test_stable_step_cap():
    import math

    from lift_drake.simulation import stable_step

    b1 = load_scenario("B1")
    # Fastest pole of B1 at theta_e: -117.25 rad/s (Table 3's design).
    assert stable_step(b1) == pytest.approx(0.85 * 3.3 / 117.2458, rel=1e-5)
    implicit = b1.replace()
    implicit.simulator.integration_scheme = "radau3"
    assert stable_step(implicit) == math.inf
    # The cap changes where the steps fall, not the accuracy: the capped
    # run stays within 1e-6 m (measured 1.1e-7 m, dense-output
    # interpolation) of a reference at accuracy 1e-12 and 2 ms steps.
    capped = simulate(b1.replace(model="minimal", duration=3.0))
    reference = b1.replace(model="minimal", duration=3.0)
    reference.simulator.accuracy = 1e-12
    reference.simulator.max_step_size = 2e-3
    assert np.abs(capped["h"] - simulate(reference)["h"]).max() < 1e-6
