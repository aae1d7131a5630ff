"""Faults and bad inputs, as a tester would try them: each gives its exit
status and one line naming the problem, and leaves no half-written or
mixed output. (The rows of the table in the reliability issue.)"""

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from fault_helpers import CLI, earlier_output, one_line, run_cli, \
    scenario_file
from lift_drake.errors import RunError, UserError
from lift_drake.scenario import Scenario, load_scenario
from lift_drake.simulation import simulate

# The tests with a time bound, a wait or concurrent processes are marked
# 'timing' (rerun beside a load in .ci/run); a bad input's refusal is not.


def no_csv_but_partial(out: Path):
    """A failed run writes no CSV under the normal name."""
    assert not any(p.name.endswith(".csv") and ".partial." not in p.name
                   for p in out.glob("*"))


@pytest.mark.parametrize("time_step", [0.02, 0.03, 0.1, 1.0])
def test_plant_time_step_beyond_the_stability_limit(tmp_path, time_step):
    path = scenario_file(tmp_path, "model: plant\nplant: {time_step: "
                         f"{time_step}, discrete_contact_approximation: sap}}\n")
    done = run_cli("run", path, "--out", tmp_path / "out")
    assert done.returncode == 2
    # B1's fastest pole, -117 rad/s: 2 / 117 = 0.0171 s.
    assert "is too long for this loop" in one_line(done)
    assert "below 0.0171 s" in one_line(done)
    assert not (tmp_path / "out").exists()


@pytest.mark.timing
@pytest.mark.parametrize("model", ["minimal", "plant", "redundant"])
def test_no_feedback_collapses_the_lift(tmp_path, model):
    """Both gains 0: open loop the lift falls (e-folding 0.18 s); the run
    stops at the ground with exit 3 and keeps its partial histories."""
    path = scenario_file(tmp_path, f"model: {model}\nlift:\n  control: "
                         "{proportional_gain: 0, derivative_gain: 0}\n")
    out = tmp_path / "out"
    done = run_cli("run", path, "--out", out, timeout=120)
    assert done.returncode == 3
    line = one_line(done)
    assert "the platform is at or below the ground" in line
    assert "t = " in line and "partial.csv" in line
    partial = np.loadtxt(out / f"case_{model}.partial.csv", delimiter=",",
                         skiprows=1)
    assert partial[-1, 0] < 2.0             # it fell within two seconds
    no_csv_but_partial(out)
    assert "rise time" not in done.stdout   # no metrics as if normal


@pytest.mark.timing
def test_stiff_gains_on_the_redundant_model_are_bounded(tmp_path):
    """Gains x1000: the explicit integrator's stable step becomes 3e-5 s;
    the estimate says so and --max-wall stops the run cleanly."""
    path = scenario_file(tmp_path, "model: redundant\nlift:\n  control: "
                         "{proportional_gain: 1.3e9, derivative_gain: 1.6e8}\n")
    start = time.perf_counter()
    done = run_cli("run", path, "--out", tmp_path / "out", "--max-wall", 2)
    assert time.perf_counter() - start < 60
    assert done.returncode == 3
    assert "estimated run time" in done.stderr
    assert "--max-wall 2 s ran out" in one_line(done)


def test_stiff_gains_on_the_plant_are_refused(tmp_path):
    path = scenario_file(tmp_path, "model: plant\nlift:\n  control: "
                         "{proportional_gain: 1.3e9, derivative_gain: 1.6e8}\n")
    done = run_cli("run", path, "--out", tmp_path / "out")
    assert done.returncode == 2
    assert "is too long for this loop" in one_line(done)


def test_fixed_step_scheme_is_capped_and_warned(tmp_path):
    """semi_explicit_euler has no error control: it used to step at
    max_step_size (50 ms) and return NaN; now its step is capped at its
    stability limit and the run warns that its error is not bounded."""
    path = scenario_file(tmp_path, "model: minimal\nsimulator: "
                         "{integration_scheme: semi_explicit_euler}\n")
    out = tmp_path / "out"
    done = run_cli("run", path, "--out", out)
    assert done.returncode == 0
    assert "has no error control" in done.stderr
    data = np.loadtxt(out / "case_minimal.csv", delimiter=",", skiprows=1)
    assert np.all(np.isfinite(data))


@pytest.mark.parametrize("simulator, match", [
    ("{integration_scheme: foo}", "integration_scheme = 'foo' is invalid"),
    ("{max_step_size: -1}", "max_step_size = -1.0 is invalid"),
    ("{accuracy: -1}", "accuracy = -1.0 is invalid: must lie in (0, 1)"),
    ("{integration_scheme: implicit_euler}",
     "'implicit_euler' is invalid for model 'minimal'"),
])
def test_bad_simulator_settings(tmp_path, simulator, match):
    path = scenario_file(tmp_path, f"model: minimal\nsimulator: {simulator}\n")
    done = run_cli("run", path, "--out", tmp_path / "out")
    assert done.returncode == 2
    assert match in one_line(done)


def test_bad_simulator_settings_from_python():
    """No SystemExit from a C++ failure: a one-line UserError before any
    simulation."""
    scenario = Scenario(model="minimal")
    scenario.simulator.integration_scheme = "implicit_euler"
    with pytest.raises(UserError, match="implicit_euler"):
        simulate(scenario)
    scenario = Scenario(model="minimal")
    scenario.simulator.accuracy = -1.0
    with pytest.raises(UserError, match="accuracy"):
        simulate(scenario)


@pytest.mark.parametrize("text, match", [
    ("output_period: 1.0e-9\n", "10,000,000,001 samples (about"),
    ("duration: 1.0e9\n", "1,000,000,000,001 samples"),
])
def test_sample_count_is_bounded(tmp_path, text, match):
    done = run_cli("run", scenario_file(tmp_path, text), "--out", tmp_path)
    assert done.returncode == 2
    line = one_line(done)
    assert match in line and "GiB" in line and "at most 1,000,000" in line


@pytest.mark.timing
def test_output_path_errors(tmp_path):
    a_file = tmp_path / "a_file"
    a_file.write_text("not a folder")
    for args in (["run", "A1", "--duration", "0.1", "--out", a_file],
                 ["campaign", "--duration", "0.1", "--out", a_file],
                 ["run", "A1", "--duration", "0.1", "--out",
                  "/proc/lift_drake_cannot_be_here"],
                 ["campaign", "--duration", "0.1", "--out",
                  "/proc/lift_drake_cannot_be_here"]):
        start = time.perf_counter()
        done = run_cli(*args)
        assert done.returncode == 2, done.stderr
        assert "cannot write" in one_line(done) or "not a folder" in \
            one_line(done)
        # Refused before any simulation, not after all of them.
        assert time.perf_counter() - start < 20
    assert a_file.read_text() == "not a folder"


def test_solver_failure_is_a_run_error(monkeypatch):
    """A RuntimeError from inside Drake's stepping ends the run as a
    RunError, with the time it happened."""
    from pydrake.systems.analysis import Simulator

    def failing_advance(self, t):
        raise RuntimeError("factorization not ready\nmore detail")

    monkeypatch.setattr(Simulator, "AdvanceTo", failing_advance)
    with pytest.raises(RunError, match="t = 0.0000 s: Drake's solver failed:"
                       " factorization not ready"):
        simulate(load_scenario("A1").replace(duration=0.1))


def _start_campaign(out: Path, *extra):
    return subprocess.Popen([*CLI, "campaign", "--out", str(out), *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)


def _children(pid: int) -> set:
    """The processes whose parent is ``pid`` (Linux /proc)."""
    found = set()
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            found.add(int(stat.parent.name))
    return found


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1]
    except OSError:
        return False
    return state.split()[0] != "Z"


@pytest.mark.timing
@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGKILL])
def test_killed_campaign_leaves_no_worker_and_the_old_result(tmp_path,
                                                             signum):
    out = tmp_path / "campaign"
    earlier_output(out, "campaign", {"tables.md": "an older campaign"})
    process = _start_campaign(out, "--jobs", "2")
    workers = set()
    deadline = time.time() + 60
    while len(workers) < 2 and time.time() < deadline:
        workers |= {p for p in _children(process.pid)
                    if "resource_tracker" not in
                    Path(f"/proc/{p}/cmdline").read_bytes().decode(
                        errors="replace")}
        time.sleep(0.1)
    assert len(workers) >= 2, "the campaign started no workers"
    time.sleep(1.0)                       # the workers are simulating
    descendants = workers | _children(process.pid)
    process.send_signal(signum)
    process.wait(timeout=30)
    deadline = time.time() + 5
    while time.time() < deadline and any(_alive(p) for p in descendants):
        time.sleep(0.1)
    assert not [p for p in descendants if _alive(p)]
    if signum == signal.SIGTERM:
        assert process.returncode == 143
        assert "Traceback" not in process.stderr.read()
    # The older result is untouched; the next campaign clears what a
    # SIGKILL could not (its staging folder inside the marker).
    assert sorted(p.name for p in out.iterdir()) == [".lift_drake",
                                                     "tables.md"]
    assert (out / "tables.md").read_text() == "an older campaign"
    leftovers = list((out / ".lift_drake").glob("staging-*"))
    assert signum == signal.SIGKILL or not leftovers
    assert sorted(os.listdir(tmp_path)) == ["campaign"]   # nothing beside


@pytest.mark.timing
def test_concurrent_campaigns_leave_one_complete_result(tmp_path):
    out = tmp_path / "campaign"
    # Without the drive scenarios: the point is the folder, not the runs.
    first = _start_campaign(out, "--duration", "0.2", "--jobs", "1",
                            "--no-drives")
    second = _start_campaign(out, "--duration", "0.2", "--jobs", "1",
                             "--no-drives")
    assert first.wait(timeout=300) == 0 and second.wait(timeout=300) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    report = (out / "report.html").read_text()
    # Every file of the folder comes from the same campaign.
    assert f'campaign-id">{metrics["campaign_id"]}<' in report
    from lift_drake.campaign import campaign_scenarios

    assert len(list((out / "timeseries").glob("*.csv"))) == \
        len(campaign_scenarios(drives=False))
    assert not list((out / ".lift_drake").glob("staging-*"))
    assert sorted(os.listdir(tmp_path)) == ["campaign"]


@pytest.mark.timing
def test_a_failed_run_in_a_worker_reaches_the_parent_as_a_run_error():
    """simulate_many on 2 processes: a collapsing case's RunError arrives
    with its message (its partial result holds Drake configs that do not
    pickle, which used to surface as a TypeError)."""
    from lift_drake.errors import RunError
    from lift_drake.scenario import load_scenario
    from lift_drake.simulation import simulate_many

    good = load_scenario("A1").replace(duration=0.5)
    bad = good.replace(name="weak")
    bad.lift.control.proportional_gain = 1.0
    bad.lift.control.derivative_gain = 1.0
    with pytest.raises(RunError, match="'weak'.*collapsed"):
        simulate_many([good, bad.replace(duration=2.0)], jobs=2)
