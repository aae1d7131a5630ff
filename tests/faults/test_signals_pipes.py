"""Exit statuses that say what happened: a signal ends every command with
128 + its number and a line saying it was stopped (never a solver
failure), and a closed pipe or a closed standard stream changes nothing
a command computes, writes or returns."""

import os
import signal
import subprocess
import time

import pytest

from fault_helpers import CLI, run_cli

pytestmark = pytest.mark.timing      # rerun beside a load in .ci/run

LONG_RUN = ["run", "B1", "--model", "plant", "--duration", "100"]


def _wait_until_running(process, seconds=120):
    """Until the run is simulating (its estimate or progress on stderr)."""
    deadline = time.time() + seconds
    while time.time() < deadline:
        line = process.stderr.readline()
        if not line or "estimated run time" in line or "simulated" in line:
            return
    raise AssertionError("the run did not start")


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGHUP,
                                    signal.SIGINT, signal.SIGUSR1])
def test_a_signal_during_a_run_is_a_stop_not_a_solver_failure(tmp_path,
                                                              signum):
    """SIGTERM during ``run`` exited 3 with "Drake's solver failed: 143"
    (the simulator's handler of C++ failures caught the SystemExit the
    signal handler raised)."""
    process = subprocess.Popen([*CLI, *LONG_RUN, "--out", str(tmp_path)],
                               stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
    _wait_until_running(process)
    time.sleep(1.0)
    process.send_signal(signum)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 128 + signum, err
    assert f"lift-drake: stopped by {signal.Signals(signum).name}" in err
    assert "solver failed" not in err and "Traceback" not in err
    assert not (tmp_path / "B1_plant.csv").exists()


def _piped(command: str, cwd) -> tuple[int, str]:
    """(exit status of lift-drake, its stderr) in ``lift-drake ... | head
    -1``, the reader gone after one line."""
    done = subprocess.run(
        ["bash", "-c", f"{command} 2>err.txt | head -1 >/dev/null; "
         "echo ${PIPESTATUS[0]}"], capture_output=True, text=True,
        cwd=cwd, timeout=900)
    return int(done.stdout.strip()), (cwd / "err.txt").read_text()


def test_a_closed_pipe_does_not_change_tunes_status(tmp_path):
    """``lift-drake tune too_fast | head -1`` exited 0 (1 without the
    pipe); it now computes, writes and returns as without it. (Its
    progress, on stderr, is the one the tuning issue asked for: the
    candidates out of the budget, the best margin so far, an ETA.)"""
    # The shipped too_fast, smaller: five candidates at one payload,
    # checked on the minimal model only.
    (tmp_path / "fast.yaml").write_text(
        "name: fast\nbase: A1\nmotion_time: 1.0\nmax_acceleration: 0.6\n"
        "payload_range: [1000.0, 1000.0]\nmax_evaluations: 5\n"
        "verify_model: minimal\n")
    command = " ".join([*CLI, "tune", "fast.yaml", "--out", "out"])
    status, err = _piped(command, tmp_path)
    assert status == 1, err
    assert "Traceback" not in err and "BrokenPipe" not in err
    assert (tmp_path / "out" / "fast_tuned.yaml").is_file()
    assert "candidate 1/5: margin" in err
    assert "best so far" in err and "to go" in err


def test_a_closed_pipe_does_not_stop_a_campaign(tmp_path):
    """``lift-drake campaign --out F | head -1`` exited 0 after 13 s
    without writing F."""
    command = " ".join([*CLI, "campaign", "--duration", "0.2", "--jobs",
                        "1", "--no-drives", "--out", "F"])
    status, err = _piped(command, tmp_path)
    assert status == 0, err
    assert (tmp_path / "F" / "report.html").is_file()
    assert (tmp_path / "F" / "tables.md").is_file()


@pytest.mark.parametrize("redirect, status", [
    (">&-", 0), ("2>&-", 0), (">&- 2>&-", 0), (">&-", 2)])
def test_closed_standard_streams(tmp_path, redirect, status):
    """``lift-drake scenarios >&-`` ended in AttributeError: 'NoneType'
    object has no attribute 'flush'."""
    args = "scenarios" if status == 0 else "run no_such_scenario"
    done = subprocess.run(["bash", "-c", f"{' '.join(CLI)} {args} "
                           f"{redirect}; echo status $?"],
                          capture_output=True, text=True, cwd=tmp_path,
                          timeout=120)
    assert done.stdout.strip().endswith(f"status {status}"), done
    assert "Traceback" not in done.stderr and "Error" not in done.stderr


def test_a_closed_stdout_still_writes_the_outputs(tmp_path):
    done = subprocess.run(["bash", "-c", f"{' '.join(CLI)} run A1 "
                           "--duration 0.2 --out out >&-"],
                          capture_output=True, text=True, cwd=tmp_path,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "out" / "A1_minimal.csv").is_file()
    assert os.listdir(tmp_path) == ["out"]


def test_usage_errors_keep_argparses_status():
    done = run_cli("run")
    assert done.returncode == 2 and "usage:" in done.stderr
    done = run_cli("--help")
    assert done.returncode == 0 and "campaign" in done.stdout
