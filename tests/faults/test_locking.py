"""One writer per output folder: an OS lock (flock) held while a command
writes, waited for by a second command (which says so), released when
the holder dies however it dies."""

import csv
import signal
import subprocess
import sys
import time

import pytest

from fault_helpers import CLI, scenario_file

pytestmark = pytest.mark.timing      # rerun beside a load in .ci/run

HOLD = """
import sys, time
from pathlib import Path
from lift_drake.outputs import open_output

with open_output(sys.argv[1], "runs"):
    print("holding", flush=True)
    while not Path(sys.argv[2]).exists():
        time.sleep(0.05)
"""


def _holder(folder, release):
    process = subprocess.Popen([sys.executable, "-c", HOLD, str(folder),
                                str(release)], stdout=subprocess.PIPE,
                               text=True)
    assert process.stdout.readline().strip() == "holding"
    return process


def _run(folder):
    return subprocess.Popen([*CLI, "run", "A1", "--duration", "0.2",
                             "--out", str(folder)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def _wait_for_message(process) -> str:
    """The first stderr line of ``process`` (read as it comes: a command
    that did not wait would print its warnings or end, not block)."""
    return process.stderr.readline()


def test_a_second_writer_waits_and_says_for_whom(tmp_path):
    folder, release = tmp_path / "runs", tmp_path / "release"
    holder = _holder(folder, release)
    run = _run(folder)
    line = _wait_for_message(run)
    assert line.startswith(f"lift-drake: waiting for process {holder.pid}")
    assert str(folder) in line
    time.sleep(1.0)
    assert run.poll() is None                 # still waiting
    assert not (folder / "A1_minimal.csv").exists()
    release.touch()
    assert holder.wait(timeout=60) == 0
    out, err = run.communicate(timeout=300)
    assert run.returncode == 0, err
    assert (folder / "A1_minimal.csv").is_file()


def test_a_killed_writer_releases_its_folder(tmp_path):
    folder, release = tmp_path / "runs", tmp_path / "release"
    holder = _holder(folder, release)
    run = _run(folder)
    assert "waiting for" in _wait_for_message(run)
    holder.send_signal(signal.SIGKILL)
    holder.wait(timeout=30)
    out, err = run.communicate(timeout=300)
    assert run.returncode == 0, err
    assert (folder / "A1_minimal.csv").is_file()


def test_two_resumed_sweeps_together_run_each_case_once(tmp_path):
    """Two ``lift-drake sweep SPEC --resume --out F`` started together both
    ran every case (results.csv: 8 rows for 4 cases). The second now waits
    for the first and then finds every case done."""
    spec = scenario_file(tmp_path, (
        "name: four\nbase: A1\nduration: 1.0\nfields:\n"
        "  - path: lift.inertia.load_mass\n"
        "    values: [500, 1000, 1500, 2000]\n"), "four.yaml")
    out = tmp_path / "sweep"
    runs = [subprocess.Popen([*CLI, "sweep", str(spec), "--resume", "--jobs",
                              "1", "--out", str(out)],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True) for _ in range(2)]
    messages = [run.communicate(timeout=600) for run in runs]
    assert [run.returncode for run in runs] == [0, 0], messages
    with open(out / "results.csv") as f:
        rows = list(csv.DictReader(f))
    assert sorted(r["case"] for r in rows) == [f"case{k:05d}"
                                               for k in range(4)]
    assert all(r["status"] == "ok" for r in rows)
