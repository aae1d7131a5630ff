"""No silent garbage, no silent waits: implausible forces are warned
about with their numbers, a stiff run says what makes it stiff before it
starts, and every long command shows its progress."""

import subprocess
import time

from fault_helpers import CLI, run_cli, scenario_file


def test_an_implausible_payload_is_warned_about(tmp_path):
    """1e9 kg ran to a peak force of 1e11 N without a word. The holding
    force named is eq. 39's at h_0, m_e g cot(theta_0), m_e = 1e9 kg plus
    the platform's, two bars' and two rollers' masses (eq. 35)."""
    import math

    path = scenario_file(tmp_path, "lift: {inertia: {load_mass: 1.0e9}}\n")
    done = run_cli("run", path, "--duration", "0.2", "--out",
                   tmp_path / "out")
    m_e = 1e9 + 848.88 + 2 * 14.148 + 2 * 0.741
    holding = m_e * 9.807 / math.tan(math.asin(0.3 / 1.2))
    assert "warning: the force that holds the lift reaches " \
        f"{holding:.4g} N (eq. 39) at h = 0.3 m" in done.stderr
    assert "lift.inertia.load_mass = 1e+09 kg" in done.stderr
    assert "beyond 1e+07 N" in done.stderr


def test_a_hundred_stages_are_warned_about(tmp_path):
    path = scenario_file(tmp_path, "lift:\n  geometry: {stages: 100}\n"
                         "  physical: {initial_height: 30, "
                         "final_height: 100}\n")
    done = run_cli("run", path, "--duration", "0.05", "--out",
                   tmp_path / "out")
    assert "lift.geometry.stages = 100" in done.stderr


def test_the_paper_pd_on_a_lift_it_was_not_designed_for(tmp_path):
    """A 2.2 m travel of three stages under the paper's PD: a peak many
    times the holding force, with the reason and the alternative."""
    done = run_cli("run", "N3_cylinder", "--model", "minimal", "--duration",
                   "0.5", "--out", tmp_path / "out")
    assert done.returncode == 0, done.stderr
    assert "times the largest force that holds the lift" in done.stderr
    assert "the paper's PD regulates to h_e from t = 0" in done.stderr
    assert "controller: tracking" in done.stderr


def test_a_stiff_run_says_why_before_it_starts(tmp_path):
    """k_c = 1e15 crawled (its ETA 160,000 s) with no diagnosis."""
    path = scenario_file(tmp_path, "lift: {control: {proportional_gain: "
                         "1.0e15}}\n")
    done = run_cli("run", path, "--out", tmp_path / "out", "--max-wall", "2")
    assert done.returncode == 3
    assert "the run is stiff:" in done.stderr
    assert "the loop's fastest pole, 8.824e+05 rad/s" in done.stderr
    assert "k_c = 1e+15 N/m" in done.stderr and "lower the gains" in \
        done.stderr


def test_a_slow_run_shows_progress_without_a_budget(tmp_path):
    """Strong guide friction (3 s) computed for 84 s with nothing on the
    screen: every run reports its progress once it takes 2 s."""
    path = scenario_file(tmp_path, "duration: 3.0\nlift: {friction: "
                         "{coulomb: 3.0e4}}\n")
    process = subprocess.Popen([*CLI, "run", str(path), "--out",
                                str(tmp_path / "out")],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True)
    start = time.perf_counter()
    line = process.stderr.readline()
    elapsed = time.perf_counter() - start
    process.communicate(timeout=600)
    assert "s simulated" in line and "to go" in line, line
    # Progress begins 2 s into the run (plus the start-up, below 60 s on
    # a loaded machine), not at its end.
    assert elapsed < 60
    assert process.returncode == 0


def test_a_sweep_says_its_cost_before_it_starts(tmp_path):
    """(The tune's progress is checked with the closed pipe, in
    test_signals_pipes.py.)"""
    spec = scenario_file(tmp_path, (
        "name: two\nbase: B1\nduration: 0.3\nfields:\n"
        "  - path: lift.inertia.load_mass\n    values: [1000, 2000]\n"),
        "two.yaml")
    done = run_cli("sweep", spec, "--jobs", "1", "--out", tmp_path / "out",
                   timeout=600)
    assert done.returncode == 0, done.stderr
    lines = done.stderr.splitlines()
    estimate = next(k for k, line in enumerate(lines)
                    if "cases (2 to run)" in line)
    assert "of wall clock and" in lines[estimate] and "MiB of disk" in \
        lines[estimate]
    first_progress = next(k for k, line in enumerate(lines)
                          if "cases," in line and "/2" in line)
    assert estimate < first_progress
    assert "accuracy" not in lines[0]        # a SAP sweep: its time step
    assert "time step 0.001 s" in lines[0]
