"""lift-drake sweep: the same table on every backend, resume after a kill,
failed cases recorded, the spec's errors."""

import csv
import os
import signal
import subprocess
import sys
import time

import pytest

from lift_drake.errors import UserError
from lift_drake.sweep import (DaskExecutor, LocalExecutor, SweepField,
                              SweepSpec, case_inputs, load_sweep_spec,
                              run_sweep, set_path)

SPEC = """\
name: grid24
base: A1
duration: 3.0
fields:
  - path: lift.inertia.load_mass
    range: {start: 0.0, stop: 3000.0, num: 6}
  - path: lift.control.natural_frequency
    values: [2.0, 3.0, 5.0, 8.0]
"""


def _table(folder):
    """The rows by case, without the wall time (the only field that
    depends on the machine's load)."""
    with open(folder / "results.csv") as stream:
        rows = sorted(csv.DictReader(stream), key=lambda r: r["case"])
    return [{k: v for k, v in r.items() if k != "wall_time"} for r in rows]


@pytest.fixture
def spec_file(tmp_path):
    path = tmp_path / "grid24.yaml"
    path.write_text(SPEC)
    return path


def test_pool_and_dask_give_identical_tables(spec_file, tmp_path):
    spec, folder = load_sweep_spec(spec_file)
    run_sweep(spec, folder, tmp_path / "pool", LocalExecutor(2),
              progress=False)
    run_sweep(spec, folder, tmp_path / "dask", DaskExecutor(workers=2),
              progress=False)
    pool, dask = _table(tmp_path / "pool"), _table(tmp_path / "dask")
    assert len(pool) == 24 and all(r["status"] == "ok" for r in pool)
    assert pool == dask
    for name in ("summary.md", "envelope.png", "histograms.png",
                 "heatmap.png"):
        assert (tmp_path / "pool" / name).stat().st_size > 0


def test_killed_sweep_resumes_without_recomputing(spec_file, tmp_path):
    out = tmp_path / "killed"
    command = [sys.executable, "-m", "lift_drake.cli", "sweep",
               str(spec_file), "--out", str(out), "--jobs", "1"]
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL,
                               stderr=subprocess.DEVNULL,
                               start_new_session=True)
    results = out / "results.csv"
    deadline = time.time() + 120
    while time.time() < deadline:
        if results.is_file() and results.read_text().count("\n") >= 6:
            break
        time.sleep(0.05)
    os.killpg(process.pid, signal.SIGKILL)
    process.wait()
    before = results.read_text()
    kept = before[:before.rfind("\n") + 1].splitlines()
    assert 6 <= len(kept) < 25           # header and at least 5 cases
    done = subprocess.run(command + ["--resume"], capture_output=True,
                          text=True)
    assert done.returncode == 0, done.stderr
    assert f"resuming: {len(kept) - 1} of 24 cases done" in done.stderr
    after = results.read_text().splitlines()
    assert after[:len(kept)] == kept     # the finished rows, untouched
    cases = [line.split(",")[0] for line in after[1:]]
    assert sorted(cases) == [f"case{k:05d}" for k in range(24)]  # once each
    # A second sweep into the folder without --resume is refused.
    again = subprocess.run(command, capture_output=True, text=True)
    assert again.returncode == 2
    assert "already holds a sweep: --resume" in again.stderr


def test_a_failed_case_is_recorded_and_the_others_complete(tmp_path):
    # k_c = 1 N/m cannot hold the lift: it collapses (a RunError).
    spec = SweepSpec(name="fails", base="A1", duration=2.0, fields=[
        SweepField(path="lift.control.proportional_gain",
                   values=[1.0, 1.3e6, 2.6e6])])
    rows = run_sweep(spec, ".", tmp_path, progress=False)
    assert [r["status"] for r in rows] == ["failed", "ok", "ok"]
    assert "collapsed" in rows[0]["error"]
    assert "Failed cases" in (tmp_path / "summary.md").read_text()


def test_random_cases_are_seeded():
    from lift_drake.sweep import Distribution

    spec = SweepSpec(mode="random", samples=5, seed=3, fields=[
        SweepField(path="lift.inertia.load_mass", distribution=Distribution(
            "normal", mean=1000.0, std=100.0))])
    first, again = case_inputs(spec.validate()), case_inputs(spec)
    assert first == again and len(first) == 5
    spec.seed = 4
    assert case_inputs(spec) != first


@pytest.mark.parametrize("path, match", [
    ("lift.inertia.load_mas", "does not exist: lift.inertia has "
     "load_mass, bar_mass"),
    ("lift.inertia.bar_moments", "is not a number"),
    ("model.x", "model is not a group of fields"),
])
def test_bad_paths(path, match):
    from lift_drake.scenario import load_scenario

    with pytest.raises(UserError, match=match):
        set_path(load_scenario("A1"), path, 1.0)


def test_a_whole_number_field_stays_whole():
    from lift_drake.scenario import load_scenario

    scenario = load_scenario("A1_3stages")
    set_path(scenario, "lift.geometry.stages", 2.0)
    assert scenario.lift.geometry.stages == 2 and isinstance(
        scenario.lift.geometry.stages, int)
    set_path(scenario, "lift.inertia.load_mass", 1500)
    assert isinstance(scenario.lift.inertia.load_mass, float)


def test_bad_specs():
    with pytest.raises(UserError, match="give exactly one of values"):
        SweepSpec(fields=[SweepField(path="duration")]).validate()
    with pytest.raises(UserError, match="draw it with mode: random"):
        from lift_drake.sweep import Distribution

        SweepSpec(fields=[SweepField(path="duration",
                                     distribution=Distribution())]
                  ).validate()
    with pytest.raises(UserError, match="fields is empty"):
        SweepSpec().validate()


def test_scheduler_without_dask_says_what_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "dask.distributed", None)
    with pytest.raises(UserError,
                       match="pip install 'lift_drake\\[cluster\\]'"):
        DaskExecutor(address="tcp://127.0.0.1:8786")


def test_the_heat_map_spans_the_fields_that_vary():
    """A field of one value sets it for every case: a grid of two varied
    fields and one fixed one still gets its heat map, of the metric the
    spec names; an unknown metric is refused with the allowed ones."""
    from lift_drake.sweep import GridRange, varied_fields

    spec = SweepSpec(fields=[
        SweepField(path="lift.inertia.load_mass", values=[0.0, 1000.0]),
        SweepField(path="lift.load.offset_y",
                   range=GridRange(-0.2, 0.2, 3)),
        SweepField(path="lift.load.tilt_stiffness", values=[2e6])],
        heatmap="peak_tilt").validate()
    assert varied_fields(spec) == ["lift.inertia.load_mass",
                                   "lift.load.offset_y"]
    spec.heatmap = "tilt"
    with pytest.raises(UserError, match="heatmap = 'tilt' is invalid: "
                       "must be one of rise_time, maximum_overshoot"):
        spec.validate()


def test_the_sweeps_accuracy_keeps_table_7s_metrics(tmp_path):
    """A sweep integrates at 1e-6 (``SweepSpec.accuracy``), not Table 7's
    1e-8: its metrics stay those of 1e-8 within the integrator's error.
    At 1e-6 relative the height is off by ~1e-6 m (measured 2.6e-6 m over
    200 cases), which moves a time read off h(t) by dh / h' ~ 1e-6 s and
    the overshoot, in % of a 0.7 m rise, by ~1e-4 %-points: the bounds
    below, 10x the measured errors (4.3e-7 %-points, 8.7e-7 s). The peak
    force is the force at t = 0, which does not depend on the integration
    (equal to the last bit)."""
    from lift_drake.sweep import SerialExecutor

    spec_text = ("name: accuracy\nbase: A1\nduration: 3.0\nfields:\n"
                 "  - path: lift.inertia.load_mass\n"
                 "    values: [0.0, 2500.0]\n"
                 "  - path: lift.control.natural_frequency\n"
                 "    values: [4.5, 5.5]\n")
    rows = {}
    for accuracy in ("", "accuracy: null\n"):
        path = tmp_path / "spec.yaml"
        path.write_text(spec_text + accuracy)
        spec, folder = load_sweep_spec(path)
        out = tmp_path / (accuracy and "table7" or "sweep")
        rows[accuracy] = run_sweep(spec, folder, out, SerialExecutor(),
                                   progress=False)
    assert spec.accuracy is None
    for fast, exact in zip(rows[""], rows["accuracy: null\n"]):
        assert fast["status"] == exact["status"] == "ok"
        assert abs(float(fast["maximum_overshoot"])
                   - float(exact["maximum_overshoot"])) < 1e-4
        for name in ("rise_time", "settling_time"):
            assert abs(float(fast[name]) - float(exact[name])) < 1e-5
        assert float(fast["peak_force"]) == float(exact["peak_force"])
    # Two integrations indeed: h(t) differs, by the integrator's error.
    import numpy as np

    dh = max(np.abs(np.load(tmp_path / "sweep" / "series" / f"{c}.npz")["h"]
                    - np.load(tmp_path / "table7" / "series"
                              / f"{c}.npz")["h"]).max()
             for c in ("case00000", "case00003"))
    assert 1e-9 < dh < 1e-5


@pytest.mark.parametrize("n, workers", [(1, 2), (24, 2), (1000, 2),
                                        (1000, 16)])
def test_batches_shrink_toward_the_end(n, workers):
    """Every case once, in order; chunks never grow, hold at most
    MAX_BATCH cases, and the last worker's share ends in single cases."""
    from lift_drake.sweep import MAX_BATCH, batches

    chunks = batches(list(range(n)), workers)
    assert [c for chunk in chunks for c in chunk] == list(range(n))
    sizes = [len(chunk) for chunk in chunks]
    assert max(sizes) <= MAX_BATCH
    assert all(a >= b for a, b in zip(sizes, sizes[1:]))
    assert sizes[-1] == 1


def test_every_metric_has_a_label_with_its_unit():
    """The heat map's colour bar and title name the metric with its unit."""
    from lift_drake.sweep import METRIC_LABELS, METRICS

    assert set(METRIC_LABELS) == set(METRICS)
    for metric in METRICS:
        assert METRIC_LABELS[metric].endswith(")"), metric
