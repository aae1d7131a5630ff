"""Speed and accuracy of every lift_drake model, side by side.

    python benchmarks/run_benchmarks.py [--repeats 3] [--out benchmarks/results]

1. Case B1 (10 s, output every 1 ms) on each model configuration: median
   wall time over ``--repeats`` runs after a warm-up (each configuration in
   a fresh process, which also gives its peak memory), real-time factor,
   and accuracy against a tight-tolerance minimal-model reference.
2. Work-precision: the SAP plant over its time step, the minimal, the
   continuous plant and the redundant models over their accuracy setting,
   with the derivative evaluations and their cost (table and PNG); what one
   evaluation of the continuous plant costs, and of what.
3. The whole campaign command, and a 3 x 3 sweep over k_c and sigma_c
   multipliers on the plant run serially and on every core (one diagram
   per process, the gains set in its context).
4. ``lift-drake tune`` of the shipped specification raise_2000kg: wall
   time, simulations and their cost.
5. Sweeps (``lift-drake sweep``): 1,000 random minimal-model cases of 10 s
   on the process pool and on a 2-worker Dask LocalCluster (the best of
   SWEEP_REPEATS runs of each, interleaved: this machine's wall clock
   varies by 10 % from run to run, as much as what is measured), once at
   Table 7's accuracy, once serially (parallel efficiency), and 100
   SAP-plant cases at 1 ms on the pool.
6. N stages: N = 1..5 (and N = 3 with the cylinder) on every model, 10 s:
   wall time, accuracy, per-step or per-evaluation cost, growth with N.
7. Drives: B1_hydraulic (10 s) on the minimal model, the SAP plant and
   the continuous plant against the same lift, plan and tracking
   controller on the ideal force drive, with the integrator's steps and
   evaluations, the scenario's implicit Radau 3 beside the explicit
   Runge-Kutta 5, and the height's difference to a tight minimal-model run with the drive.
8. Stability: ``lift-drake stability``'s analysis of 1,000 cases; a 10 s
   run of B1's lift on its wheels against the same run welded.

``--only SECTION ...`` runs some sections (models, work_precision,
closed_chain_costs, campaign, sweep, tuning, sweeps, stages, drives,
stability) and keeps the others' figures
from the existing results.json.

``--baseline DIR`` times every configuration of 1. on another checkout too
(same machine, same run), for a before/after.

Writes results.json and results.md (and work_precision.png) into --out.
"""

import argparse
import contextlib
import json
import math
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent

# (label, model, changes of the B1 scenario)
# The default build ({}) is the one a baseline checkout is timed with too:
# the LeafSystems up to issue 27, on the plant the C++ symbolic laws since
# (``controller_blocks: auto``).
CONFIGURATIONS = [
    ("minimal, LeafSystem controller", "minimal", {}),
    ("minimal, primitive controller", "minimal",
     {"controller_blocks": "primitives"}),
    ("plant 1 ms, default controller", "plant", {}),
    ("plant 1 ms, LeafSystem controller", "plant",
     {"controller_blocks": "leaf_systems"}),
    ("plant 1 ms, primitive controller", "plant",
     {"controller_blocks": "primitives"}),
    ("plant 1.8 ms, default controller", "plant", {"time_step": 1.8e-3}),
    ("plant 1.8 ms, primitive controller", "plant",
     {"controller_blocks": "primitives", "time_step": 1.8e-3}),
    ("redundant augmented, LeafSystem controller", "redundant", {}),
    ("redundant partitioned, primitive controller", "redundant",
     {"controller_blocks": "primitives", "redundant_method": "partitioned"}),
    ("redundant partitioned, primitive controller, accuracy 1e-7",
     "redundant", {"controller_blocks": "primitives",
                   "redundant_method": "partitioned", "accuracy": 1e-7}),
    ("continuous plant, default controller", "continuous_plant", {}),
    ("continuous plant, primitive controller", "continuous_plant",
     {"controller_blocks": "primitives"}),
    ("continuous plant, primitive controller, accuracy 1e-7",
     "continuous_plant", {"controller_blocks": "primitives",
                          "accuracy": 1e-7}),
]


def b1_scenario(model: str, changes: dict):
    from lift_drake.scenario import load_scenario

    changes = dict(changes)
    scenario = load_scenario("B1").replace(model=model)
    if "time_step" in changes:
        scenario.plant.time_step = changes.pop("time_step")
    if "accuracy" in changes:
        scenario.simulator.accuracy = changes.pop("accuracy")
    if "max_step_size" in changes:
        scenario.simulator.max_step_size = changes.pop("max_step_size")
    return scenario.replace(**changes)


def _timed_runs(model: str, changes: dict, repeats: int,
                code: str | None = None) -> dict:
    """Worker (a fresh process): warm-up, then ``repeats`` timed runs of
    ``simulate()`` as a whole (build + run + recording) and on a diagram
    built once, and the user-space instructions of one more whole run
    (None without a counter). ``code``: the folder of another lift_drake checkout to
    time instead of this one (the before of a before/after)."""
    if code is not None:
        sys.path.insert(0, code)
    from lift_drake.diagram import build_diagram
    from lift_drake.simulation import simulate

    scenario = b1_scenario(model, changes)
    simulate(scenario)                                     # warm-up
    walls, wholes, built_runs, result = [], [], [], None
    built = build_diagram(scenario)
    for _ in range(repeats):
        start = time.perf_counter()
        result = simulate(scenario)
        wholes.append(time.perf_counter() - start)
        walls.append(result.wall_time)
        start = time.perf_counter()
        simulate(scenario, lift_diagram=built)
        built_runs.append(time.perf_counter() - start)
    counter = _counter()
    with counter or contextlib.nullcontext():
        simulate(scenario)
    peak_kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return {"walls": walls, "wholes": wholes, "built_runs": built_runs,
            "instructions": counter and counter.instructions,
            "h": result["h"], "time": result.time,
            "statistics": getattr(result, "statistics", {}),
            "violation": (None if result.constraint_violation is None
                          else float(result.constraint_violation.max())),
            "duration": scenario.duration, "peak_rss_mib": peak_kib / 1024}


def in_fresh_process(function, *args):
    with ProcessPoolExecutor(max_workers=1,
                             mp_context=get_context("spawn")) as pool:
        return pool.submit(function, *args).result()


def reference_height():
    """B1 on the minimal model at accuracy 1e-12, steps <= 2 ms."""
    from lift_drake.simulation import simulate

    result = simulate(b1_scenario("minimal", {"accuracy": 1e-12,
                                              "max_step_size": 2e-3}))
    return result.time, result["h"]


def accuracy_figures(h, t, ref_t, ref_h, h_e=1.0) -> dict:
    from lift_drake.metrics import maximum_overshoot

    assert np.allclose(t, ref_t, rtol=0, atol=1e-9)
    return {"max_abs_dh": float(np.max(np.abs(h - ref_h))),
            "steady_state_error": float(abs(h[-1] - h_e)),
            "overshoot_difference_pct": float(
                maximum_overshoot(h, h_e) - maximum_overshoot(ref_h, h_e))}


def model_speed(repeats: int, ref, progress, baseline=None) -> list:
    """Each configuration in a fresh process; with ``baseline`` (another
    checkout's folder) the same configuration on that code too, right
    after, on the same machine."""
    rows = []
    for label, model, changes in CONFIGURATIONS:
        progress(f"  {label} ...")
        run = in_fresh_process(_timed_runs, model, changes, repeats)
        median = statistics.median(run["walls"])
        row = {"configuration": label, "model": model,
               "median_wall_s": median, "walls_s": run["walls"],
               "median_simulate_s": statistics.median(run["wholes"]),
               "median_simulate_built_s": statistics.median(
                   run["built_runs"]),
               "instructions": run["instructions"],
               "real_time_factor": run["duration"] / median,
               "peak_rss_mib": run["peak_rss_mib"],
               "max_constraint_violation": run["violation"],
               "statistics": run["statistics"],
               **accuracy_figures(run["h"], run["time"], *ref)}
        if baseline is not None:
            try:
                before = in_fresh_process(_timed_runs, model, changes,
                                          repeats, baseline)
            except Exception as e:    # e.g. a model the baseline lacks
                progress(f"    (baseline: {type(e).__name__}: "
                         f"{str(e).splitlines()[0][:100]})")
                rows.append(row)
                continue
            row["before"] = {
                "median_wall_s": statistics.median(before["walls"]),
                "median_simulate_s": statistics.median(before["wholes"]),
                "median_simulate_built_s": statistics.median(
                    before["built_runs"]),
                "instructions": before["instructions"]}
        rows.append(row)
    return rows


MUJOCO_STEPS = (2e-3, 1e-3, 5e-4, 2e-4)
MUJOCO_IMPEDANCES = ((0.9, 0.95), (0.99, 0.999), (0.9999, 0.9999))
"""MuJoCo's time steps and closure impedances (solimp d_min, d_max; the
first is MuJoCo's default) of the peer comparison (mujoco_peer.py)."""
MUJOCO_EQUAL_ERROR = 1e-5
"""m: the steady-state error at which issue 27 compares the SAP plant
with MuJoCo (the SAP plant's largest step that keeps it: 1.8 ms)."""


def _mujoco_runs(time_step: float, impedance, repeats: int) -> dict:
    """Worker (a fresh process): warm-up, then ``repeats`` timed MuJoCo
    runs of case B1 (mujoco_peer.simulate_mujoco)."""
    sys.path.insert(0, str(HERE))
    from mujoco_peer import simulate_mujoco

    scenario = b1_scenario("plant", {})
    runs = [simulate_mujoco(scenario, time_step, impedance)
            for _ in range(repeats + 1)]
    counter = _counter()
    with counter or contextlib.nullcontext():
        simulate_mujoco(scenario, time_step, impedance)
    return {"walls": [r["wall"] for r in runs[1:]], "h": runs[-1]["h"],
            "time": runs[-1]["time"],
            "instructions": counter and counter.instructions}


def _counter():
    """``instructions.Counter()`` (None where the machine has none)."""
    if str(HERE) not in sys.path:
        sys.path.insert(0, str(HERE))
    from instructions import Counter

    return Counter()


def mujoco(repeats: int, ref, progress) -> dict:
    """MuJoCo against the SAP and continuous plants on case B1, in one run
    (issue 27's targets): each MuJoCo configuration and the two plants'
    defaults (SAP at 1.8 ms, its largest step with a steady-state error
    below 1e-5 m; the continuous plant at accuracy 1e-7, the loosest that
    keeps h within 1e-6 m of the reference) in fresh
    processes, the whole call timed. None when mujoco is not installed."""
    try:
        import mujoco as _mujoco
    except ImportError:
        progress("  mujoco is not installed (pip install mujoco): skipped")
        return None
    rows = []
    for impedance in MUJOCO_IMPEDANCES:
        for time_step in MUJOCO_STEPS:
            progress(f"  MuJoCo {time_step:g} s, impedance {impedance} ...")
            run = in_fresh_process(_mujoco_runs, time_step, impedance,
                                   repeats)
            h = run["h"]
            finite = bool(np.all(np.isfinite(h)))
            rows.append({"time_step": time_step, "impedance": impedance,
                         "median_simulate_s": statistics.median(
                             run["walls"]),
                         "instructions": run["instructions"],
                         "finite": finite,
                         **(accuracy_figures(np.interp(ref[0], run["time"],
                                                       h), ref[0], *ref)
                            if finite else {})})
    peers = {}
    for label, model, changes in (
            ("SAP plant 1.8 ms", "plant", {"time_step": 1.8e-3}),
            ("continuous plant, accuracy 1e-7", "continuous_plant",
             {"accuracy": 1e-7})):
        progress(f"  {label} ...")
        run = in_fresh_process(_timed_runs, model, changes, repeats)
        peers[label] = {"median_simulate_s": statistics.median(
            run["wholes"]),
            "instructions": run["instructions"],
            **accuracy_figures(run["h"], run["time"], *ref)}
    return {"mujoco_version": _mujoco.__version__, "runs": rows,
            "plants": peers}


def work_precision(ref, progress) -> dict:
    from lift_drake.simulation import simulate

    plant = []
    for dt in (5e-3, 2e-3, 1e-3, 5e-4):
        progress(f"  plant dt = {dt * 1e3:g} ms ...")
        # At 5 ms SAP's closures open by 1.4 mm at the force peak: beyond
        # the default closure_tolerance (1 mm) that stops a normal run,
        # but this sweep measures exactly that error.
        r = simulate(b1_scenario("plant", {"time_step": dt,
                                           "controller_blocks": "primitives",
                                           "closure_tolerance": 0.05}))
        plant.append({"time_step": dt, "wall_s": r.wall_time,
                      **accuracy_figures(r["h"], r.time, *ref)})
    continuous = {}
    for model, accuracies, repeats in (
            ("minimal", (1e-4, 1e-6, 1e-8, 1e-10), 3),
            ("continuous_plant", (1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-10), 3),
            ("redundant", (1e-6, 1e-7, 1e-8), 1)):
        rows = continuous[model] = []
        for accuracy in accuracies:
            progress(f"  {model} accuracy = {accuracy:g} ...")
            scenario = b1_scenario(model, {"accuracy": accuracy,
                                           "controller_blocks": "primitives"})
            simulate(scenario.replace(duration=0.5))         # warm-up
            runs = [simulate(scenario) for _ in range(repeats)]
            r = runs[-1]
            wall = statistics.median(run.wall_time for run in runs)
            evaluations = r.statistics["derivative_evaluations"]
            rows.append({"accuracy": accuracy, "wall_s": wall,
                         "derivative_evaluations": evaluations,
                         "steps": r.statistics["steps"],
                         "us_per_evaluation": 1e6 * wall / evaluations,
                         **accuracy_figures(r["h"], r.time, *ref)})
    return {"plant": plant, **continuous}


def closed_chain_costs(progress) -> dict:
    """What one derivative evaluation and one projection of the continuous
    plant cost, and the Drake calls inside (median of 2000, microseconds)."""
    from lift_drake.models.continuous_plant import ContinuousPlantLiftModel
    from lift_drake.parameters import LiftParameters

    progress("  continuous plant: cost per evaluation ...")
    chain = ContinuousPlantLiftModel(LiftParameters()).chain
    x = np.concatenate([chain.default_positions, np.full(chain.n_v, 0.1)])
    u = np.array([-1e5])
    plant, context = chain._plant_context(float, x=x)

    def per_call(function, n=2000):
        function()
        start = time.perf_counter()
        for _ in range(n):
            function()
        return 1e6 * (time.perf_counter() - start) / n

    return {
        "accelerations_us": per_call(lambda: chain.accelerations(x, u)),
        "projection_us": per_call(lambda: chain.project(x[:chain.n_q],
                                                        x[chain.n_q:])),
        "closure_jacobians_and_bias_us": per_call(
            lambda: chain.jacobian(with_bias=True)),
        "mass_matrix_us": per_call(lambda: plant.CalcMassMatrix(context)),
        "bodies_with_closure_points": len(chain._groups),
    }


def campaign_time(progress) -> dict:
    progress("  lift-drake campaign ...")
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "lift_drake.cli", "campaign",
                        "--out", out], check=True, capture_output=True)
        wall = time.perf_counter() - start
        inner = json.loads((Path(out) / "metrics.json").read_text())
    return {"command_wall_s": wall,
            "campaign_wall_s": inner["campaign_wall_time"]}


def sweep(progress) -> dict:
    from lift_drake.design import feedback_gains
    from lift_drake.simulation import default_jobs, simulate_many

    base = b1_scenario("plant", {"controller_blocks": "primitives"})
    k_c, sigma_c = feedback_gains(base.lift)
    scenarios = []
    for k_scale in (0.5, 1.0, 2.0):
        for sigma_scale in (0.5, 1.0, 2.0):
            s = base.replace(name=f"k{k_scale}_s{sigma_scale}")
            s.lift.control.proportional_gain = k_scale * k_c
            s.lift.control.derivative_gain = sigma_scale * sigma_c
            scenarios.append(s)
    walls = {}
    for jobs in (1, default_jobs()):
        progress(f"  sweep of {len(scenarios)} plant runs, jobs = {jobs} ...")
        start = time.perf_counter()
        simulate_many(scenarios, jobs=jobs)
        walls[jobs] = time.perf_counter() - start
    serial, parallel = walls[1], walls[default_jobs()]
    return {"runs": len(scenarios), "jobs": default_jobs(),
            "serial_wall_s": serial, "parallel_wall_s": parallel,
            "speed_up": serial / parallel}


def tuning(progress) -> dict:
    """``lift-drake tune`` on the shipped specifications: the tracking
    controller through a servo (raise_2000kg), the valve controller on
    the hydraulic drive (raise_hydraulic) and the speed controller on the
    electric drive (raise_electric)."""
    from lift_drake.tuning import load_spec, tune

    out = {}
    for name in ("raise_2000kg", "raise_hydraulic", "raise_electric"):
        progress(f"  lift-drake tune {name} ...")
        spec, folder = load_spec(name)
        margins = []
        result = tune(spec, folder, log=lambda count, budget, margin, best:
                      margins.append(margin))
        out[name] = {"spec": spec.name, "wall_s": result.wall_time,
                     "candidates": len(margins),
                     "simulations": result.simulations,
                     "simulated_s": result.simulated_seconds,
                     "s_per_simulation": result.wall_time
                     / result.simulations,
                     "verified": result.verified, "binding": result.binding,
                     "smallest_margin": max(margins),
                     "design": result.design.describe()}
    return out


def sweeps(progress) -> dict:
    from lift_drake.simulation import default_jobs
    from lift_drake.sweep import (DaskExecutor, Distribution, LocalExecutor,
                                  SerialExecutor, SweepField, SweepSpec,
                                  run_sweep)

    jobs = default_jobs()
    out = {"jobs": jobs}
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        for name, model in (("minimal", "minimal"), ("plant", "plant")):
            (folder / f"{name}.yaml").write_text(
                f"name: {name}\nmodel: {model}\n"
                "controller_blocks: primitives\n")

        def spec(base, samples, accuracy=SweepSpec.accuracy):
            # accuracy: the sweep's default (1e-6); None: the base's,
            # Table 7's 1e-8.
            return SweepSpec(name=base, base=f"{base}.yaml", mode="random",
                             samples=samples, seed=1, accuracy=accuracy,
                             fields=[
                SweepField(path="lift.inertia.load_mass",
                           distribution=Distribution(low=0.0, high=2500.0)),
                SweepField(path="lift.control.natural_frequency",
                           distribution=Distribution(
                               "normal", mean=5.0, std=0.5))])

        def timed(label, spec_, executor):
            progress(f"  sweep: {label} ...")
            start = time.perf_counter()
            rows = run_sweep(spec_, folder, folder / label, executor,
                             progress=False)
            wall = time.perf_counter() - start
            assert all(r["status"] == "ok" for r in rows), label
            return wall

        pool, dask = [], []
        for k in range(SWEEP_REPEATS):
            pool.append(timed(f"minimal1000pool{k}", spec("minimal", 1000),
                              LocalExecutor(jobs)))
            dask.append(timed(f"minimal1000dask{k}", spec("minimal", 1000),
                              DaskExecutor(workers=jobs)))
        out["minimal_1000_pool_runs_s"] = pool
        out["minimal_1000_dask_runs_s"] = dask
        out["minimal_1000_pool_s"] = min(pool)
        out["minimal_1000_dask_s"] = min(dask)
        out["minimal_1e-8_1000_pool_s"] = timed(
            "minimal1e-8pool", spec("minimal", 1000, accuracy=None),
            LocalExecutor(jobs))
        out["minimal_1000_serial_s"] = timed(
            "minimal1000serial", spec("minimal", 1000), SerialExecutor())
        out["plant_100_pool_s"] = timed("plant100pool", spec("plant", 100),
                                        LocalExecutor(jobs))
    out["parallel_efficiency"] = out["minimal_1000_serial_s"] / (
        jobs * out["minimal_1000_pool_s"])
    out["dask_overhead"] = out["minimal_1000_dask_s"] / \
        out["minimal_1000_pool_s"] - 1.0
    return out


SWEEP_REPEATS = 3


STAGE_MODELS = (
    # (label, model, scenario changes, accuracy)
    ("minimal", "minimal", {}, None),
    ("plant 1 ms", "plant", {}, None),
    ("continuous plant, accuracy 1e-7", "continuous_plant", {}, 1e-7),
    ("continuous plant, accuracy 1e-8", "continuous_plant", {}, 1e-8),
    ("redundant augmented", "redundant", {}, None),
    ("redundant partitioned", "redundant",
     {"redundant_method": "partitioned"}, None),
)


def _stage_scenario(stages: int, actuator: str, model: str, changes: dict,
                    accuracy=None):
    from lift_drake.scenario import load_scenario
    from lift_drake.sizing import with_stages

    base = load_scenario(f"N3_{actuator}")
    scenario = base.replace(lift=with_stages(base.lift, stages),
                            model=model, controller_blocks="primitives",
                            **changes)
    if accuracy is not None:
        scenario.simulator.accuracy = accuracy
    return scenario


def _stage_runs(stages, actuator, model, changes, accuracy, repeats):
    """Worker (a fresh process): the reference (minimal model, accuracy
    1e-12, steps <= 2 ms), a warm-up and ``repeats`` timed 10 s runs."""
    from lift_drake.models import model_class
    from lift_drake.simulation import simulate

    reference = _stage_scenario(stages, actuator, "minimal", {}, 1e-12)
    reference.simulator.max_step_size = 2e-3
    ref = simulate(reference)
    scenario = _stage_scenario(stages, actuator, model, changes, accuracy)
    simulate(scenario.replace(duration=0.2))                 # warm-up
    runs = [simulate(scenario) for _ in range(repeats)]
    r = runs[-1]
    wall = statistics.median(run.wall_time for run in runs)
    evaluations = r.statistics.get("derivative_evaluations")
    steps = round(scenario.duration / scenario.plant.time_step) \
        if model_class(model).is_discrete else None
    return {"wall_s": wall, "repeats": repeats,
            "repartitions": r.statistics.get("repartitions"),
            "max_abs_dh": float(np.abs(r["h"] - ref["h"]).max()),
            "derivative_evaluations": evaluations,
            "us_per_evaluation": (1e6 * wall / evaluations
                                  if evaluations else None),
            "us_per_step": 1e6 * wall / steps if steps else None}


def stages(progress, repeats: int, only=None, previous=None) -> dict:
    """Case B1's controller on N = 1..5 stages of the paper's lift (the
    N3_roller scenario's lift with N stages over the same bar angles) on
    every model, 10 s, each configuration in a fresh process: wall time,
    accuracy against the minimal model at 1e-12, per-step (SAP) or
    per-evaluation cost; N = 3 also with the cylinder (N3_cylinder). The
    redundant model (5-20 s a run) is timed once after its warm-up.
    ``only``: re-measure the configurations whose label contains it and
    keep the others' rows from ``previous`` (the last results)."""
    from lift_drake.models import model_class

    rows = []
    cases = [(n, "roller") for n in range(1, 6)] + [(3, "cylinder")]
    kept = {(r["configuration"], r["stages"], r["actuator"]): r
            for r in (previous or {}).get("rows", [])}
    for label, model, changes, accuracy in STAGE_MODELS:
        for n, actuator in cases:
            if only and only not in label and (label, n, actuator) in kept:
                rows.append(kept[label, n, actuator])
                continue
            progress(f"  {label}, N = {n}, {actuator} ...")
            # A model expected to cost half its simulated time or more
            # (the redundant one) is timed once.
            slow = model_class(model).expected_cost >= 0.5
            row = in_fresh_process(_stage_runs, n, actuator, model, changes,
                                   accuracy, 1 if slow else repeats)
            rows.append({"configuration": label, "model": model,
                         "stages": n, "actuator": actuator, **row})
    return {"rows": rows}


def _stage_growth(rows, label, key):
    """(cost at N = 3 / cost at N = 1, exponent p of cost ~ N^p from N = 1
    to N = 5) of the roller rows of ``label``."""
    by_n = {r["stages"]: r[key] for r in rows
            if r["configuration"] == label and r["actuator"] == "roller"}
    return by_n[3] / by_n[1], math.log(by_n[5] / by_n[1]) / math.log(5)


EXPLICIT = ("runge_kutta5", 1e-6)
"""The explicit scheme and accuracy of the force rows, and of the hydraulic
rows beside the scenario's implicit Radau 3 at 1e-5."""
# (label, model, drive, (integration scheme, accuracy) or None: the
# scenario's)
DRIVE_CONFIGURATIONS = [
    ("minimal, force", "minimal", "force", EXPLICIT),
    ("minimal, hydraulic", "minimal", "hydraulic", None),
    ("minimal, hydraulic, runge_kutta5 at 1e-6", "minimal", "hydraulic",
     EXPLICIT),
    ("plant 1 ms, force", "plant", "force", None),
    ("plant 1 ms, hydraulic (stepped with it)", "plant", "hydraulic", None),
    ("continuous plant, force", "continuous_plant", "force", EXPLICIT),
    ("continuous plant, hydraulic", "continuous_plant", "hydraulic", None),
    ("continuous plant, hydraulic, runge_kutta5 at 1e-6",
     "continuous_plant", "hydraulic", EXPLICIT),
]
DRIVE_TARGETS = {"minimal": 2.0, "plant": 1.5, "continuous_plant": 2.0}
"""The issue's targets: wall with the hydraulic drive / wall with the
ideal force, per model."""


def drive_scenario(model: str, drive: str, scheme, accuracy=None):
    """B1_hydraulic on ``model``; ``drive`` 'force': the same lift, plan
    and limits under the tracking controller on the ideal force."""
    from lift_drake.scenario import load_scenario

    scenario = load_scenario("B1_hydraulic").replace(model=model)
    if drive == "force":
        scenario = scenario.replace(controller="tracking")
        scenario.drive.type = "force"
    if scheme is not None:
        scenario.simulator.integration_scheme = scheme
    if accuracy is not None:
        scenario.simulator.accuracy = accuracy
    return scenario


def _drive_run(model, drive, integration=None) -> dict:
    """Worker (a fresh process): a warm-up (the same run over 0.2 s: the
    process's first simulate() loads scipy's BLAS for threadpoolctl,
    0.77 G instructions, and writes out the laws, as every other
    section's warm-up does), then one timed run after the diagram's
    build (these runs take seconds to minutes: one each);
    ``integration``: (scheme, accuracy) or None (the scenario's)."""
    from lift_drake.diagram import build_diagram
    from lift_drake.simulation import simulate

    scheme, accuracy = integration or (None, None)
    scenario = drive_scenario(model, drive, scheme, accuracy)
    simulate(scenario.replace(duration=0.2))                # warm-up
    built = build_diagram(scenario)
    counter = _counter()
    with counter or contextlib.nullcontext():
        result = simulate(scenario, lift_diagram=built)
    return {"wall_s": result.wall_time, "record_s": result.record_time,
            "h": result["h"],
            "instructions": counter and counter.instructions,
            "time": result.time,
            "statistics": {k: v for k, v in result.statistics.items()
                           if isinstance(v, (int, float))}}


def drives(progress) -> dict:
    progress("  reference: minimal, hydraulic, accuracy 1e-10 ...")
    ref = in_fresh_process(_drive_run, "minimal", "hydraulic",
                           ("runge_kutta5", 1e-10))
    rows = []
    for label, model, drive, integration in DRIVE_CONFIGURATIONS:
        progress(f"  {label} ...")
        run = in_fresh_process(_drive_run, model, drive, integration)
        n = min(len(run["h"]), len(ref["h"]))
        rows.append({"configuration": label, "model": model, "drive": drive,
                     "wall_s": run["wall_s"], "record_s": run["record_s"],
                     "instructions": run["instructions"],
                     "steps": run["statistics"].get("steps"),
                     "derivative_evaluations": run["statistics"].get(
                         "derivative_evaluations"),
                     "max_abs_dh": (float(np.max(np.abs(
                         run["h"][:n] - ref["h"][:n])))
                         if drive == "hydraulic" else None)})
    for row in rows:
        force = next(r for r in rows if r["model"] == row["model"]
                     and r["drive"] == "force")
        row["ratio_to_force"] = row["wall_s"] / force["wall_s"]
        row["instructions_to_force"] = (
            row["instructions"] / force["instructions"]
            if row["instructions"] and force["instructions"] else None)
    return {"rows": rows, "targets": DRIVE_TARGETS}


def stability(progress) -> dict:
    """``lift-drake stability``'s analysis of B1 over 1,000 cases (10
    heights x 5 placements x 20 directions), the best of 3 (target 10 s)."""
    from lift_drake.scenario import load_scenario
    from lift_drake.stability import analyze_stability

    scenario = load_scenario("B1")
    scenario.stability.heights = 10
    scenario.stability.directions = 20
    progress("  static stability of B1, 1,000 cases ...")
    walls = []
    for _ in range(3):
        start = time.perf_counter()
        result = analyze_stability(scenario)
        walls.append(time.perf_counter() - start)
    dynamic = {}
    for wheels in (False, True, False, True, False, True):
        label = "on wheels" if wheels else "welded"
        progress(f"  B1's lift raised by the tracking controller, 10 s, "
                 f"{label} ...")
        run = in_fresh_process(_dynamic_stability_run, wheels)
        dynamic.setdefault(label, []).append(run)
    welded = min(r["total_s"] for r in dynamic["welded"])
    wheeled = min(r["total_s"] for r in dynamic["on wheels"])
    return {"cases": len(result.cases), "wall_s": min(walls),
            "walls": walls, "target_s": 10.0,
            "dynamic": {"welded_s": welded, "on_wheels_s": wheeled,
                        "ratio": wheeled / welded, "target_ratio": 3.0,
                        "runs": dynamic}}


def _dynamic_stability_run(wheels: bool) -> dict:
    """B1's lift raised 0.3 -> 1.0 m by the tracking controller on the SAP
    plant (1 ms), 10 s, on the default chassis on 5 deg of lateral slope
    in the design wind (``wheels``) or welded: the whole ``simulate()``."""
    from lift_drake.scenario import load_scenario
    from lift_drake.simulation import simulate

    scenario = load_scenario("B1_on_wheels")
    scenario.stability.on_wheels = wheels
    scenario.duration = 10.0
    result = simulate(scenario.validate())
    return {"total_s": result.total_time, "simulate_s": result.wall_time,
            "final_height": float(result["h"][-1])}


def markdown(results: dict) -> str:
    m = results["machine"]
    measured = results.get("measured", {})
    lines = [f"Machine of the last run: {m['cpu']}, {m['cores']} cores, "
             f"Python {m['python']}, Drake {m['drake']}, {m['date']}."
             + (f" Baseline (before): commit {results['baseline']['commit']}."
                if "baseline" in results else ""), "",
             "Each section's run: " + "; ".join(
                 f"{name} {measured[name]['date']} ({measured[name]['cpu']})"
                 if name in measured else f"{name} an earlier run (its "
                 "machine not recorded)" for name in SECTIONS
                 if name in results)
             + ".", "",
             "**Case B1, 10 s, output every 1 ms** (median of "
             f"{results['repeats']} runs after a warm-up; reference: minimal "
             "model at accuracy 1e-12)", "",
             "| configuration | wall (s) | real-time factor | peak RSS (MiB) |"
             " max abs(dh) (m) | steady-state error (m) | overshoot diff (%) |"
             " max constraint violation (m) |",
             "|---|---|---|---|---|---|---|---|"]
    for r in results["models"]:
        violation = r["max_constraint_violation"]
        lines.append(
            f"| {r['configuration']} | {r['median_wall_s']:.3f} | "
            f"{r['real_time_factor']:.1f} | {r['peak_rss_mib']:.0f} | "
            f"{r['max_abs_dh']:.2e} | {r['steady_state_error']:.2e} | "
            f"{r['overshoot_difference_pct']:+.2e} | "
            f"{'-' if violation is None else f'{violation:.2e}'} |")
    lines += ["", "**Whole `simulate()`** (median, seconds): the simulation "
              "itself (`wall_time`: stepping or integration), `simulate()` "
              "on a diagram built once (run + recording) and its ratio to "
              "the simulation, and `simulate()` with its build, and the "
              "user-space instructions of one `simulate()` with its build "
              "(benchmarks/instructions.py: unlike the wall clock they do "
              "not move with the machine's load)"
              + ("; before: the same on the baseline code, same machine, "
                 "same run (its continuous models' `wall_time` included "
                 "their sampling)" if "baseline" in results else "") + ".",
              "", "| configuration | simulation | simulate(), built | ratio |"
              " simulate() with build | instructions (G) |"
              + (" before: simulation | before: simulate(), built |"
                 " before: with build | before: instructions (G) |"
                 if "baseline" in results else ""),
              "|---|---|---|---|---|---|"
              + ("---|---|---|---|" if "baseline" in results else "")]

    for r in results["models"]:
        line = (f"| {r['configuration']} | {r['median_wall_s']:.4f} | "
                f"{r['median_simulate_built_s']:.4f} | "
                f"{r['median_simulate_built_s'] / r['median_wall_s']:.2f} | "
                f"{r['median_simulate_s']:.4f} | {_giga(r)} |")
        if "before" in r:
            b = r["before"]
            line += (f" {b['median_wall_s']:.4f} | "
                     f"{b['median_simulate_built_s']:.4f} | "
                     f"{b['median_simulate_s']:.4f} | {_giga(b)} |")
        lines.append(line)
    wp = results["work_precision"]
    lines += ["", "**Work-precision**", "",
              "| model | setting | wall (s) | max abs(dh) (m) |"
              " steady-state error (m) |", "|---|---|---|---|---|"]
    for r in wp["plant"]:
        lines.append(f"| plant | time step {r['time_step'] * 1e3:g} ms | "
                     f"{r['wall_s']:.3f} | {r['max_abs_dh']:.2e} | "
                     f"{r['steady_state_error']:.2e} |")
    for model in ("minimal", "continuous_plant", "redundant"):
        for r in wp[model]:
            lines.append(
                f"| {model} | accuracy {r['accuracy']:g} "
                f"({r['derivative_evaluations']} evaluations, "
                f"{r['us_per_evaluation']:.0f} us each) | "
                f"{r['wall_s']:.4f} | {r['max_abs_dh']:.2e} | "
                f"{r['steady_state_error']:.2e} |")
    k = results["closed_chain_costs"]
    lines += ["", "**Continuous plant, one evaluation** (median of 2000): "
              f"accelerations {k['accelerations_us']:.0f} us, of which the "
              f"closure Jacobians and bias accelerations "
              f"{k['closure_jacobians_and_bias_us']:.0f} us "
              f"({k['bodies_with_closure_points']} bodies, 2 Drake calls "
              f"each) and the mass matrix {k['mass_matrix_us']:.1f} us; one "
              f"projection after a step {k['projection_us']:.0f} us."]
    c, s = results["campaign"], results["sweep"]
    lines += ["", f"**Campaign**: `lift-drake campaign` {c['command_wall_s']:.1f}"
              f" s wall ({c['campaign_wall_s']:.1f} s inside the command).",
              "", f"**Sweep** of {s['runs']} plant runs (3 x 3 k_c, sigma_c "
              f"multipliers): {s['serial_wall_s']:.1f} s serial, "
              f"{s['parallel_wall_s']:.1f} s on {s['jobs']} processes, "
              f"speed-up {s['speed_up']:.2f}."]
    if "sweeps" in results:
        w = results["sweeps"]
        lines += ["", f"**Sweeps** (random payload and f_n, primitive "
                  f"controller blocks, metrics every 10 ms, {w['jobs']} "
                  f"workers): 1,000 minimal-model cases of 10 s in "
                  f"{w['minimal_1000_pool_s']:.1f} s on the process pool "
                  "at the sweep's accuracy 1e-6 (target 15 s; "
                  f"{w.get('minimal_1e-8_1000_pool_s', 0):.1f} s at Table "
                  "7's 1e-8) and "
                  f"{w['minimal_1000_dask_s']:.1f} s on "
                  f"a Dask LocalCluster (overhead "
                  f"{w['dask_overhead'] * 100:+.0f} %, target 10 %), the "
                  f"best of {len(w['minimal_1000_pool_runs_s'])} runs each ("
                  + ", ".join(f"{x:.1f}" for x in
                              w["minimal_1000_pool_runs_s"])
                  + " and " + ", ".join(f"{x:.1f}" for x in
                                        w["minimal_1000_dask_runs_s"])
                  + f" s); serially {w['minimal_1000_serial_s']:.1f} s "
                  f"(parallel efficiency {w['parallel_efficiency']:.2f}, "
                  "target 0.8); 100 SAP-plant cases at 1 ms in "
                  f"{w['plant_100_pool_s']:.1f} s (target 60 s)."]
    if "stages" in results:
        rows = results["stages"]["rows"]
        lines += ["", "**N stages** (case B1's PD, gains designed for each "
                  "lift, 10 s, primitive controller blocks; max abs(dh) "
                  "against the minimal model at 1e-12; targets: SAP per step "
                  "at N = 3 <= 2.5 x N = 1, continuous plant at N = 3 within "
                  "1e-6 m in <= 1.5 s, redundant at N = 3 <= 15 s)", "",
                  "| model | N | actuator | wall (s) | max abs(dh) (m) |"
                  " per step / evaluation (us) | evaluations |",
                  "|---|---|---|---|---|---|---|"]
        for r in rows:
            cost = r["us_per_step"] or r["us_per_evaluation"]
            lines.append(
                f"| {r['configuration']} | {r['stages']} | {r['actuator']} |"
                f" {r['wall_s']:.3f} | {r['max_abs_dh']:.2e} | "
                f"{cost:.0f} | {r['derivative_evaluations'] or '-'} |")
        growth = []
        for label, _, _, _ in STAGE_MODELS:
            # A discrete model's rows carry a cost per step, the others'
            # per evaluation.
            first = next(r for r in rows if r["configuration"] == label)
            key = ("us_per_step" if first["us_per_step"] is not None
                   else "us_per_evaluation")
            ratio, power = _stage_growth(rows, label, key)
            wall_ratio, wall_power = _stage_growth(rows, label, "wall_s")
            growth.append(f"{label}: cost per {key[7:]} x{ratio:.2f} at "
                          f"N = 3, ~N^{power:.2f} over 1..5 (10 s run "
                          f"x{wall_ratio:.2f}, ~N^{wall_power:.2f})")
        lines += ["", "Growth with N: " + "; ".join(growth) + "."]
    if "drives" in results:
        lines += ["", "**Drives** (B1_hydraulic, 10 s, one run each after "
                  "the build; the force rows: the same lift, plan and limits "
                  "under the tracking controller on the ideal force; max "
                  "abs(dh) against the minimal model with the drive at "
                  "accuracy 1e-10; targets, hydraulic / force: "
                  + ", ".join(f"{m} {t:g} x" for m, t in
                              results["drives"]["targets"].items())
                  + "; run: the integration's wall clock alone, recording: "
                  "the samples' after it; instructions: user-space "
                  "instructions of the simulate() call, run and recording, "
                  "which unlike the wall clock do not move with the "
                  "machine's load, benchmarks/instructions.py)",
                  "", "| configuration | run (s) | x force | recording (s) "
                  "| instructions (G) | x force | steps | evaluations | "
                  "max abs(dh) (m) |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for r in results["drives"]["rows"]:
            dh = "-" if r["max_abs_dh"] is None else f"{r['max_abs_dh']:.2e}"
            count = r.get("instructions")
            ratio = r.get("instructions_to_force")
            record = r.get("record_s")
            lines.append(
                f"| {r['configuration']} | {r['wall_s']:.2f} | "
                f"{r['ratio_to_force']:.1f} | "
                f"{'-' if record is None else f'{record:.2f}'} | "
                f"{'-' if count is None else f'{count / 1e9:.2f}'} | "
                f"{'-' if ratio is None else f'{ratio:.2f}'} | "
                f"{r['steps'] or '-'} | "
                f"{r['derivative_evaluations'] or '-'} | {dh} |")
    if "stability" in results:
        t = results["stability"]
        lines += ["", f"**Static stability** `lift-drake stability B1`'s "
                  f"analysis, {t['cases']:,} cases: {t['wall_s']:.2f} s "
                  f"(best of 3: {', '.join(f'{w:.2f}' for w in t['walls'])};"
                  f" target {t['target_s']:g} s)."]
        if "dynamic" in t:
            d = t["dynamic"]
            lines += ["", f"**Dynamic stability**: B1's lift raised 0.3 -> "
                      "1.0 m by the tracking controller on the SAP plant "
                      "(1 ms), 10 s, whole `simulate()` (build, run, "
                      "recording), best of 3 interleaved fresh processes: "
                      f"welded {d['welded_s']:.2f} s, on its wheels (5 deg "
                      f"slope, design wind) {d['on_wheels_s']:.2f} s: "
                      f"{d['ratio']:.2f} x (target {d['target_ratio']:g} "
                      "x)."]
    if "tuning" in results:
        runs = results["tuning"]
        if "spec" in runs:                  # a record of one specification
            runs = {runs["spec"]: runs}
        for t in runs.values():
            lines += ["", f"**Tuning** `lift-drake tune {t['spec']}`: "
                      f"{t['wall_s']:.1f} s wall, {t['candidates']} "
                      f"candidates, {t['simulations']} simulations "
                      f"({t['simulated_s']:.0f} s simulated, "
                      f"{t['s_per_simulation']:.3f} s each on average, the "
                      "SAP checks included); "
                      f"{'met' if t['verified'] else 'NOT met'}, smallest "
                      f"margin {t['smallest_margin']:+.3f} ({t['binding']})"
                      + (f"; {t['design']}" if "design" in t else "") + "."]
    if results.get("mujoco"):
        lines += mujoco_markdown(results["mujoco"])
    return "\n".join(lines) + "\n"


def _giga(record: dict) -> str:
    """A record's user-space instructions in G ('-' where not counted)."""
    count = record.get("instructions")
    return f"{count / 1e9:.3f}" if count else "-"


def mujoco_markdown(m: dict) -> list:
    """The peer table and issue 27's two ratios, per MuJoCo impedance: the
    SAP plant's whole call against MuJoCo's fastest configuration with a
    steady-state error of at most MUJOCO_EQUAL_ERROR (equal accuracy), and
    the continuous plant's against MuJoCo at 0.2 ms."""
    lines = ["", f"**MuJoCo {m['mujoco_version']} beside the plants**, case "
             "B1, 10 s, the paper's controller in Python before each "
             "`mj_step`, output every 1 ms; whole call (model compile, "
             "stepping, recording), median (`benchmarks/mujoco_peer.py`; "
             "closures: `connect` equalities with solref = 2 steps and the "
             "impedance given); instructions: user-space instructions of "
             "one whole call (benchmarks/instructions.py), which do not "
             "move with the machine's load as its wall clock does (an "
             "instruction's time differs between the codes, so their "
             "ratio is not the wall clock's)", "",
             "| configuration | whole call (s) | instructions (G) | "
             "max abs(dh) (m) | steady-state error (m) | "
             "overshoot diff (%) |", "|---|---|---|---|---|---|"]

    for label, r in m["plants"].items():
        lines.append(f"| {label} | {r['median_simulate_s']:.3f} | "
                     f"{_giga(r)} | {r['max_abs_dh']:.2e} | "
                     f"{r['steady_state_error']:.2e}"
                     f" | {r['overshoot_difference_pct']:+.2e} |")
    for r in m["runs"]:
        label = (f"MuJoCo {r['time_step'] * 1e3:g} ms, impedance "
                 f"{r['impedance'][0]:g}-{r['impedance'][1]:g}")
        if not r["finite"]:
            lines.append(f"| {label} | {r['median_simulate_s']:.3f} | "
                         f"{_giga(r)} | diverged | | |")
            continue
        lines.append(f"| {label} | {r['median_simulate_s']:.3f} | "
                     f"{_giga(r)} | {r['max_abs_dh']:.2e} | "
                     f"{r['steady_state_error']:.2e}"
                     f" | {r['overshoot_difference_pct']:+.2e} |")

    def ratio(plant, peer):
        """The wall clock's ratio and, where counted, the instructions'."""
        text = (f"{plant['median_simulate_s'] / peer['median_simulate_s']:.2f}"
                " x")
        if plant.get("instructions") and peer.get("instructions"):
            text += (f" (instructions "
                     f"{plant['instructions'] / peer['instructions']:.2f} x)")
        return text

    sap, continuous = m["plants"].values()
    sap_ratios, continuous_ratios = [], []
    for impedance in MUJOCO_IMPEDANCES:
        runs = [r for r in m["runs"] if tuple(r["impedance"]) == impedance]
        name = f"impedance {impedance[0]:g}-{impedance[1]:g}"
        equal = [r for r in runs if r["finite"] and r["steady_state_error"]
                 <= MUJOCO_EQUAL_ERROR]
        if equal:
            best = min(equal, key=lambda r: r["median_simulate_s"])
            sap_ratios.append(
                f"{ratio(sap, best)} MuJoCo with {name} (at "
                f"{best['time_step'] * 1e3:g} ms, "
                f"{best['steady_state_error']:.2e} m)")
        else:
            sap_ratios.append(f"MuJoCo with {name} does not reach "
                              f"{MUJOCO_EQUAL_ERROR:g} m at these steps")
        at_02 = [r for r in runs if r["time_step"] == 2e-4]
        if at_02:
            continuous_ratios.append(
                f"{ratio(continuous, at_02[0])} MuJoCo at 0.2 ms with {name}")
    labels = list(m["plants"])
    lines += ["", f"{labels[0]} (steady-state error "
              f"{sap['steady_state_error']:.2e} m), against MuJoCo's fastest "
              f"run with a steady-state error <= {MUJOCO_EQUAL_ERROR:g} m: "
              + "; ".join(sap_ratios) + ".",
              "", f"{labels[1]} (max abs(dh) {continuous['max_abs_dh']:.2e}"
              " m): " + "; ".join(continuous_ratios) + "."]
    return lines


def work_precision_png(results: dict, filename: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from lift_drake.figures import save_figure

    figure, axis = plt.subplots(figsize=(6, 4))
    wp = results["work_precision"]
    for key, marker, label in (
            ("plant", "o-", "SAP plant (time step)"),
            ("minimal", "^-", "minimal (accuracy)"),
            ("continuous_plant", "D-", "continuous plant (accuracy)"),
            ("redundant", "s-", "redundant (accuracy)")):
        axis.loglog([r["wall_s"] for r in wp[key]],
                    [max(r["max_abs_dh"], 1e-16) for r in wp[key]],
                    marker, label=label)
    axis.set_xlabel("wall time of 10 s of case B1 (s)")
    axis.set_ylabel("max |h - h_ref| (m)")
    axis.grid(True, which="both", alpha=0.3)
    axis.legend(fontsize=7)
    figure.tight_layout()
    save_figure(figure, filename)


SECTIONS = ("models", "work_precision", "closed_chain_costs", "campaign",
            "sweep", "tuning", "sweeps", "stages", "drives", "stability",
            "mujoco")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", default=str(HERE / "results"))
    parser.add_argument("--baseline", help="folder of another lift_drake "
                        "checkout (e.g. a git worktree of an older commit) "
                        "to time beside this one, configuration by "
                        "configuration")
    parser.add_argument("--only", nargs="+", choices=SECTIONS,
                        help="run only these sections, keeping the others "
                        "from the existing results.json")
    parser.add_argument("--stage-configurations", metavar="TEXT",
                        help="the stages section: re-measure only the "
                        "configurations whose label contains TEXT")
    args = parser.parse_args()
    if args.repeats < 1:
        parser.error(f"--repeats {args.repeats} is invalid: must be >= 1")
    from lift_drake.io import write_text_atomic

    progress = lambda text: print(text, flush=True)  # noqa: E731
    from lift_drake.campaign import machine_info

    out = Path(args.out)
    sections = args.only or SECTIONS
    results = {}
    if args.only and (out / "results.json").is_file():
        results = json.loads((out / "results.json").read_text())
    results.update({"machine": machine_info(), "repeats": args.repeats})
    if {"models", "work_precision", "mujoco"} & set(sections):
        progress("reference ...")
        ref = reference_height()
    if args.baseline:
        baseline = str(Path(args.baseline).resolve())
        commit = subprocess.run(["git", "-C", baseline, "rev-parse",
                                 "--short", "HEAD"], capture_output=True,
                                text=True).stdout.strip()
        results["baseline"] = {"folder": baseline, "commit": commit}
    if "models" in sections:
        progress("models on case B1:")
        results["models"] = model_speed(args.repeats, ref, progress,
                                        args.baseline and baseline)
    if "work_precision" in sections:
        progress("work-precision:")
        results["work_precision"] = work_precision(ref, progress)
    if "closed_chain_costs" in sections:
        results["closed_chain_costs"] = closed_chain_costs(progress)
    for name, function in (("campaign", campaign_time), ("sweep", sweep),
                           ("tuning", tuning), ("sweeps", sweeps)):
        if name in sections:
            results[name] = function(progress)
    if "drives" in sections:
        progress("drives on case B1:")
        results["drives"] = drives(progress)
    if "stability" in sections:
        results["stability"] = stability(progress)
    if "mujoco" in sections:
        progress("MuJoCo beside the plants on case B1:")
        results["mujoco"] = mujoco(args.repeats, ref, progress)
    if "stages" in sections:
        progress("N stages:")
        results["stages"] = stages(progress, args.repeats,
                                   args.stage_configurations,
                                   results.get("stages"))
    # Which machine and day each section comes from: --only keeps the
    # other sections of an earlier run, perhaps on another machine.
    measured = results.setdefault("measured", {})
    for name in sections:
        measured[name] = {"date": results["machine"]["date"],
                          "cpu": results["machine"]["cpu"]}
    write_text_atomic(out / "results.json", json.dumps(results, indent=2)
                      + "\n")
    write_text_atomic(out / "results.md", markdown(results))
    work_precision_png(results, out / "work_precision.png")
    print()
    print(markdown(results))
    print(f"wrote {out}/results.json, results.md, work_precision.png")


if __name__ == "__main__":
    main()
