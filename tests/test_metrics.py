import math

import numpy as np
import pytest

from lift_drake.metrics import (maximum_overshoot, rise_time, settling_time,
                                steady_state_error)

T = np.linspace(0.0, 10.0, 10001)   # 1 ms samples


def first_order(t, y0, y_e, tau):
    return y_e + (y0 - y_e) * np.exp(-t / tau)


def test_first_order_from_zero():
    # y = 1 - exp(-t/tau): t10 = tau ln(10/9), t90 = tau ln 10, settles
    # (5 % band) at tau ln 20, no overshoot.
    tau = 0.5
    y = first_order(T, 0.0, 1.0, tau)
    # Linear interpolation between 1 ms samples: error O(dt^2 y'') ~ 1e-6 s.
    assert rise_time(T, y, 1.0) == pytest.approx(tau * math.log(9), abs=1e-5)
    assert settling_time(T, y, 1.0) == pytest.approx(tau * math.log(20),
                                                     abs=1e-5)
    assert maximum_overshoot(y, 1.0) < 0
    assert steady_state_error(y, 1.0) == pytest.approx(math.exp(-20))


def test_start_above_ten_percent_measures_from_zero():
    # The paper's convention: h(0) = 0.3 h_e > 0.1 h_e, so t10 = 0.
    tau = 0.5
    y = first_order(T, 0.3, 1.0, tau)
    t90 = tau * math.log(0.7 / 0.1)
    assert rise_time(T, y, 1.0) == pytest.approx(t90, abs=1e-5)


def test_damped_oscillation_overshoot_and_settling():
    # y = 1 - e^{-zeta w t} (cos w_d t + zeta/sqrt(1-zeta^2) sin w_d t):
    # overshoot exp(-pi zeta / sqrt(1 - zeta^2)) x 100 %.
    zeta, omega = 0.3, 2 * math.pi
    omega_d = omega * math.sqrt(1 - zeta**2)
    y = 1 - np.exp(-zeta * omega * T) * (
        np.cos(omega_d * T) + zeta / math.sqrt(1 - zeta**2)
        * np.sin(omega_d * T))
    expected = math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2)) * 100
    # The peak is sampled within 1 ms: relative error O((w dt)^2) ~ 4e-5.
    assert maximum_overshoot(y, 1.0) == pytest.approx(expected, rel=1e-4)
    # Settling: the last exit from the band lies where the envelope-bounded
    # error crosses 0.05; check against a brute-force scan.
    outside = np.nonzero(np.abs(y - 1) > 0.05)[0]
    t_last = settling_time(T, y, 1.0)
    assert T[outside[-1]] <= t_last <= T[outside[-1] + 1]


def test_never_settles_and_never_rises():
    y = 0.5 * np.ones_like(T)
    assert math.isnan(settling_time(T, y, 1.0))
    assert math.isnan(rise_time(T, y, 1.0))
    assert settling_time(T, np.ones_like(T), 1.0) == 0.0


def test_motion_metrics_of_a_tracked_smoothstep():
    """The tracking controller on A1 along the smoothstep over T_a = 2.5 s
    (minimal model, accuracy 1e-8, 1 ms samples)."""
    from lift_drake.comparison import Case
    from lift_drake.controllers.plans import smoothstep_plan
    from lift_drake.metrics import motion_metrics
    from lift_drake.simulation import simulate

    run = simulate(Case("A1", "tracking", False).scenario(duration=4.0))
    m = motion_metrics(run, smoothstep_plan(0.3, 1.0, 2.5))
    lift = run.scenario.lift
    # The smoothstep's largest h'' is 6 D / T_a^2 at its ends; the samples'
    # one-sided difference at t = 0 is off by dt/2 h''' (4e-4 relative).
    assert m.peak_acceleration == pytest.approx(6 * 0.7 / 2.5**2, rel=1e-3)
    assert m.rms_tracking_error < 1e-6
    # Eq. (39) integrates to m_e g dh: the actuator's work is that plus
    # what the roller dampers take (0.27 % measured), never less.
    _, m_e, _ = lift.lumped_masses()
    lifted = m_e * lift.g * 0.7
    assert lifted < m.actuator_energy < 1.01 * lifted
    assert m.peak_force == pytest.approx(np.abs(run["control_force"]).max())


def test_a_fault_reports_the_height_lost_and_the_descent_speed():
    """A platform at 1.0 m that, from the fault at t = 2 s, sinks at a
    speed v (1 - exp(-(t - 2)/tau)) until t = 6 s and is then stopped: it
    loses v (4 - tau (1 - exp(-4/tau))) by the stop, its peak descent speed
    is v (1 - exp(-4/tau)), and at the end it is still. (Exact samples of
    the closed form; the lowest sample is the stop's, so to round-off.)"""
    from lift_drake.drives import Fault
    from lift_drake.metrics import fault_metrics
    from lift_drake.models import LIFT_STATE_NAMES
    from lift_drake.scenario import load_scenario
    from lift_drake.simulation import RunResult

    v, tau = 0.05, 0.5
    t = np.linspace(0.0, 8.0, 8001)
    s = np.clip(t - 2.0, 0.0, 4.0)
    h = 1.0 - v * (s - tau * (1 - np.exp(-s / tau)))
    h_dot = np.where((t > 2.0) & (t < 6.0), -v * (1 - np.exp(-s / tau)), 0.0)
    state = np.zeros((len(t), 6))
    state[:, 2], state[:, 3] = h, h_dot
    scenario = load_scenario("A1")
    scenario.faults = [Fault(type="hose_burst", time=2.0),
                       Fault(type="emergency_stop", time=20.0)]  # after T
    result = RunResult(scenario=scenario, time=t,
                       signals={"lift_state": state,
                                "control_force": np.zeros((len(t), 1))},
                       signal_columns={"lift_state": LIFT_STATE_NAMES,
                                       "control_force": ("control_force",)},
                       wall_time=0.0)
    [burst] = fault_metrics(result)
    assert burst.type == "hose_burst" and burst.height_at_fault == 1.0
    assert burst.height_lost == pytest.approx(
        v * (4 - tau * (1 - math.exp(-4 / tau))), rel=1e-12)
    assert burst.peak_descent_speed == pytest.approx(
        v * (1 - math.exp(-4 / tau)), rel=1e-5)
    # (the peak is the sample 1 ms before the stop: relative difference
    # exp(-8) 1e-3 / tau = 7e-7)
    assert burst.final_descent_speed == 0.0
