"""Numbers that used to end in a traceback (or exhaust the memory): each
is now a one-line error naming the value and the allowed range, before
any work; in a sweep, a case that fails for any reason is a failed row."""

import csv

import pytest

from fault_helpers import one_line, run_cli, scenario_file

SWEEP = ("name: s\nbase: A1\nduration: 0.5\nmode: {mode}\nsamples: 4\n"
         "fields:\n  - path: lift.inertia.load_mass\n{field}")


@pytest.mark.parametrize("mode, field, match", [
    ("random", "    distribution: {kind: normal, mean: 1000, std: -5}\n",
     "distribution.std = -5.0 is invalid: must be a finite number >= 0"),
    ("random", "    distribution: {kind: uniform, low: 10, high: 1}\n",
     "distribution.high = 1.0 is invalid: must be >= low = 10.0"),
    ("random", "    distribution: {kind: normal, mean: .nan, std: 1}\n",
     "distribution.mean = nan is invalid: must be a finite number"),
    ("grid", "    range: {start: 0, stop: 1, num: 1000000000}\n",
     "range.num = 1000000000 is invalid: must be a whole number from 1 "
     "to 1,000,000"),
    ("grid", "    values: [1, .inf]\n",
     "values[1] = inf is invalid: must be a finite number"),
])
def test_bad_sweep_numbers(tmp_path, mode, field, match):
    path = scenario_file(tmp_path, SWEEP.format(mode=mode, field=field),
                         "sweep.yaml")
    done = run_cli("sweep", path, "--out", tmp_path / "out")
    assert done.returncode == 2
    assert match in one_line(done)
    assert not (tmp_path / "out").exists()


def test_a_grid_product_beyond_the_bound_is_refused(tmp_path):
    """Two fields of 1,000 and 1,001 values: 1,001,000 cases, counted
    without listing them, refused before any is built."""
    text = ("name: s\nbase: A1\nfields:\n" + "".join(
        f"  - path: lift.{path}\n    range: {{start: 1, stop: 2, num: "
        f"{num}}}\n" for path, num in (("inertia.load_mass", 1000),
                                       ("inertia.bar_mass", 1001))))
    done = run_cli("sweep", scenario_file(tmp_path, text, "s.yaml"),
                   "--out", tmp_path / "out")
    assert done.returncode == 2
    assert "the grid's 1000 x 1001 = 1,001,000 cases are too many: a " \
        "sweep runs at most 1,000,000" in one_line(done)


def test_a_motion_time_beyond_reach_is_refused(tmp_path):
    """``motion_time: 1e9`` ended in brentq's ValueError."""
    path = scenario_file(tmp_path, "name: t\nbase: A1\nmotion_time: 1e9\n",
                         "spec.yaml")
    done = run_cli("tune", path, "--out", tmp_path / "out")
    assert done.returncode == 2
    assert "motion_time = 1000000000.0 s is invalid" in one_line(done)


@pytest.mark.parametrize("args, match", [
    (["statics", "--points", "1000000000"],
     "must be a whole number from 1 to 10,000"),
    (["statics", "--heights", "nan"], "must be a finite number"),
    (["campaign", "--jobs", "1000000"],
     "must be a whole number from 1 to 256"),
    (["run", "A1", "--duration", "inf"], "must be a finite number > 0"),
    (["sweep", "payload_gain", "--dask-local", "0"],
     "must be a whole number from 1 to 256"),
])
def test_bad_command_line_numbers(tmp_path, args, match):
    done = run_cli(*args, "--out", tmp_path / "out")
    assert done.returncode == 2
    assert "Traceback" not in done.stderr and "MemoryError" not in \
        done.stderr
    assert match in done.stderr


def test_a_mount_too_soft_for_its_load_is_one_line(tmp_path):
    """``tilt_stiffness: 1e-6`` with an offset load: LinAlgError (Singular
    matrix) in settle_mount; now the smallest stiffness that holds it."""
    path = scenario_file(tmp_path, "model: plant\nlift: {load: {offset_x: "
                         "0.3, tilt_stiffness: 1.0e-6}}\n")
    done = run_cli("run", path, "--duration", "0.1", "--out",
                   tmp_path / "out")
    assert done.returncode == 2
    line = one_line(done)
    assert "tilt_stiffness = 1e-06 N m/rad is too soft to hold the load" \
        in line
    assert "the mount holds it from k_t = 5.855e+04 N m/rad" in line


def test_a_failing_case_is_a_row_not_the_end_of_the_sweep(tmp_path,
                                                          monkeypatch):
    """The soft mount above in a sweep left a header-only results.csv.
    Beyond the cases checked before the start (``CHECKED_CASES``), a case
    that cannot be built fails as a row with its reason, and the others
    run."""
    import lift_drake.sweep as sweep
    from lift_drake.sweep import load_sweep_spec, run_sweep

    base = scenario_file(tmp_path, "model: continuous_plant\nduration: "
                         "0.3\nlift: {load: {offset_x: 0.3, "
                         "tilt_stiffness: 1.0e5}}\n", "base.yaml")
    spec_path = scenario_file(tmp_path, (
        f"name: soft\nbase: {base.name}\nfields:\n"
        "  - path: lift.load.tilt_stiffness\n"
        "    values: [1.0e5, 1.0e-6, 2.0e5]\n"), "soft.yaml")
    spec, folder = load_sweep_spec(spec_path)
    # The case is one the up-front check does not build (a large sweep's).
    monkeypatch.setattr(sweep, "check_cases", lambda base, cases: None)
    rows = run_sweep(spec, folder, tmp_path / "out", progress=False)
    assert [r["status"] for r in rows] == ["ok", "failed", "ok"]
    assert "too soft to hold the load" in rows[1]["error"]
    with open(tmp_path / "out" / "results.csv") as f:
        assert len(list(csv.DictReader(f))) == 3


@pytest.mark.parametrize("duration, period", [(1e6, 1.0), (10.0, 1e-9),
                                              (1e9, 1e-3), (7.3, 3.1e-6)])
def test_the_sample_limit_suggests_values_it_accepts(duration, period):
    """It suggested 'output_period >= 1 s' for the 1 s it refused. Both of
    its suggestions now pass the check they come from."""
    import re

    from lift_drake.errors import UserError
    from lift_drake.scenario import Scenario

    with pytest.raises(UserError) as refused:
        Scenario(duration=duration, output_period=period).validate()
    message = str(refused.value)
    suggested_period = float(re.search(r"output_period = ([0-9.e+-]+) s, or",
                                       message).group(1))
    suggested_duration = float(re.search(r"duration <= ([0-9.e+-]+) s",
                                         message).group(1))
    Scenario(duration=duration, output_period=suggested_period).validate()
    Scenario(duration=suggested_duration, output_period=period).validate()


def test_a_large_sweep_checks_a_bounded_set_of_cases(monkeypatch):
    """A sweep of 100,000 cases printed its first line after 79 s (each
    case built once before any ran); the up-front check now builds at
    most CHECKED_CASES plus each field's extremes."""
    import lift_drake.sweep as sweep
    from lift_drake.sweep import SweepField, SweepSpec, named_cases

    spec = SweepSpec(name="big", fields=[
        SweepField(path="lift.inertia.load_mass",
                   range=sweep.GridRange(0.0, 2000.0, 1000)),
        SweepField(path="lift.control.actuation_time",
                   range=sweep.GridRange(1.0, 3.0, 100))]).validate()
    built = []
    monkeypatch.setattr(sweep, "make_case",
                        lambda base, name, inputs: built.append(name))
    cases = named_cases(spec)
    assert len(cases) == 100_000
    sweep.check_cases(None, cases)
    assert len(built) <= sweep.CHECKED_CASES + 4
    # The extremes of each field are among them.
    values = [cases[name] for name in built]
    for path in ("lift.inertia.load_mass", "lift.control.actuation_time"):
        assert {min(v[path] for v in values), max(v[path] for v in values)} \
            == {min(c[path] for c in cases.values()),
                max(c[path] for c in cases.values())}
