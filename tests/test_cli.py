import subprocess
import sys

import pytest

from lift_drake.cli import main


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "lift_drake.cli", *args],
                          capture_output=True, text=True)


def test_design_summary():
    done = run_cli("design")
    assert done.returncode == 0
    assert "1.30821e+06" in done.stdout and "poles" in done.stdout


@pytest.mark.parametrize("args, match", [
    (["run", "B7"], "unknown scenario 'B7'"),
    (["run", "BAD_YAML"], "bad.yaml"),
    (["run", "BAD_VALUE"], "duration = -2"),
    (["design", "--params", "NO_FILE"], "no such file"),
    (["analyze", "B1"], "model = 'plant' cannot be linearized"),
])
def test_errors_are_one_line(tmp_path, args, match):
    bad_yaml = tmp_path / "bad.yaml"
    bad_yaml.write_text("model: [plant\n")
    bad_value = tmp_path / "bad_value.yaml"
    bad_value.write_text("duration: -2\n")
    substitutions = {"BAD_YAML": str(bad_yaml), "BAD_VALUE": str(bad_value),
                     "NO_FILE": str(tmp_path / "none.yaml")}
    done = run_cli(*[substitutions.get(a, a) for a in args])
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and match in lines[0], done.stderr
    assert "Traceback" not in done.stderr


def test_bad_duration_argument():
    done = run_cli("campaign", "--duration", "-1")
    assert done.returncode == 2
    assert "'-1' is invalid: must be a finite number > 0" in done.stderr


def test_run_writes_csv_and_html(tmp_path, capsys):
    html = tmp_path / "run.html"
    assert main(["run", "B1", "--duration", "0.05", "--out",
                 str(tmp_path), "--html", str(html)]) == 0
    assert (tmp_path / "B1_plant.csv").is_file()
    text = html.read_text()
    assert text.startswith("<!DOCTYPE html>") or "<html" in text[:200]
    out = capsys.readouterr().out
    assert "rise time" in out and "maximum overshoot" in out
    # It names the file it wrote, and no meshcat address that dies with
    # the process.
    assert f"wrote {html}" in out and "http://" not in out


def test_statics_command():
    done = run_cli("statics", "--heights", "0.3", "1.0")
    assert done.returncode == 0
    assert "-18726.3" in done.stdout and "-109338" in done.stdout
    done = run_cli("statics", "--heights", "1.3")
    assert done.returncode == 2 and "(0, N L) = (0, 1.2)" in done.stderr


def test_html_recording_of_a_continuous_model(tmp_path):
    html = tmp_path / "a1.html"
    assert main(["run", "A1", "--duration", "0.3", "--out", str(tmp_path),
                 "--html", str(html)]) == 0
    assert len(html.read_text()) > 100_000     # the geometry is embedded


@pytest.mark.parametrize("model", ["plant", "minimal"])
def test_three_stage_cylinder_lift_runs_and_is_drawn(tmp_path, model):
    """N3_cylinder on the SAP plant (drawn while it runs) and on the
    minimal model (replayed on the plant's geometry): the recording of the
    three stages' 12 bars is larger than that of one stage's 4."""
    sizes = {}
    for scenario in ("N3_cylinder", "A1_cylinder"):
        html = tmp_path / f"{scenario}.html"
        assert main(["run", scenario, "--model", model, "--duration",
                     "0.05", "--out", str(tmp_path), "--html",
                     str(html)]) == 0
        sizes[scenario] = len(html.read_text())
    assert sizes["N3_cylinder"] > sizes["A1_cylinder"] + 2_000


def test_a_pipe_that_closes_ends_quietly():
    done = subprocess.run(
        f"{sys.executable} -m lift_drake.cli scenarios | head -n 1",
        shell=True, capture_output=True, text=True)
    assert done.returncode == 0
    assert done.stdout.startswith("A1")
    assert "Traceback" not in done.stderr and "BrokenPipe" not in done.stderr


def test_short_run_warns(tmp_path):
    done = run_cli("run", "A1", "--duration", "0.5", "--out", str(tmp_path))
    assert done.returncode == 0
    assert "warning: duration = 0.5 s ends before the motion" in done.stderr
    # A1's slowest pole is -8.4 rad/s: it settles 0.48 s after T_a = 2.5 s.
    done = run_cli("run", "A1", "--duration", "2.8", "--out", str(tmp_path))
    assert "ends before the lift settles" in done.stderr
    done = run_cli("run", "A1", "--duration", "3.1", "--out", str(tmp_path))
    assert "warning" not in done.stderr


def test_metrics_table_digits(tmp_path):
    done = run_cli("run", "A1", "--out", str(tmp_path))
    lines = {line.split("  ")[1].strip(): line for line in
             done.stdout.splitlines() if line.startswith("  ")}
    assert "0.1789 s" in lines["rise time"]                 # Table 8
    assert "3.699 %" in lines["maximum overshoot"]
    assert "7.6157e+05 N" in lines["peak force on the lift"]


def test_analyze_command(tmp_path):
    done = run_cli("analyze", "A1", "--out", str(tmp_path))
    assert done.returncode == 0, done.stderr
    assert "phase margin: 86.43 deg" in done.stdout
    assert (tmp_path / "A1_loop.json").is_file()
    assert (tmp_path / "A1_bode.png").is_file()


def test_statics_of_a_cylinder_lift(tmp_path):
    """The sizing table of a scenario's lift over its own range h_0..h_e:
    the cylinder's length, its stroke from h_0 and the holding force, and
    the CSV and figure it writes."""
    done = run_cli("statics", "N3_cylinder", "--points", "3",
                   "--out", str(tmp_path))
    assert done.returncode == 0, done.stderr
    assert "3 stage(s), cylinder" in done.stdout
    # l from 0.3526 to 0.7570 m, F from 2.62e5 to 9.64e4 N (eq. 39).
    assert "0.3526" in done.stdout and "262036" in done.stdout
    assert "0.7570" in done.stdout and "96359.9" in done.stdout
    lines = (tmp_path / "statics.csv").read_text().splitlines()
    assert lines[0].startswith("height,theta,actuator_position,stroke")
    assert len(lines) == 4
    assert (tmp_path / "statics.png").stat().st_size > 10_000
    done = run_cli("statics", "N3_cylinder", "--params",
                   "scenarios/lift_paper.yaml")
    assert done.returncode == 2 and "not both" in done.stderr


def test_a_run_with_a_hose_burst_reports_the_descent(tmp_path):
    """B1_hydraulic on the minimal model without load holding, the hose
    bursting at 0.2 s: the run prints the height at the burst, the height
    lost and the descent speeds (their values: tests/drives/
    test_hydraulic.py and tests/test_metrics.py)."""
    from lift_drake.paths import SCENARIO_DIR

    text = (SCENARIO_DIR / "B1_hydraulic.yaml").read_text().replace(
        "model: plant", "model: minimal").replace(
        "duration: 10.0", "duration: 0.6\nfaults: [{type: hose_burst, "
        "time: 0.2}]").replace(
        "    load_holding: {nominal_flow: 1.6e-3}",
        "    load_holding: {type: none}")
    path = tmp_path / "burst.yaml"
    path.write_text(text)
    done = run_cli("run", str(path), "--out", str(tmp_path / "out"))
    assert done.returncode == 0, done.stderr
    [line] = [line for line in done.stdout.splitlines()
              if "hose burst at t = 0.2 s" in line]
    lost = float(line.split("height lost ")[1].split(" m")[0])
    assert lost > 1e-3           # it falls: 0.4 s through a 4 mm hole


def test_stability_command(tmp_path):
    """lift-drake stability: the table by height, the verdict and its three
    files (their numbers: tests/test_stability.py)."""
    import json

    done = run_cli("stability", "B1", "--out", str(tmp_path / "s"))
    assert done.returncode == 0, done.stderr
    assert "worst margin" in done.stdout and "it stands" in done.stdout
    data = json.loads((tmp_path / "s" / "stability_summary.json")
                      .read_text())
    assert data["cases"] == 11 * 5 * 8 and data["stands"] is True
    header = (tmp_path / "s" / "stability_cases.csv").read_text() \
        .splitlines()[0]
    assert header.startswith("height,placement_dx,placement_dy,direction,"
                             "reaction_1")
    assert (tmp_path / "s" / "stability.png").stat().st_size > 0
