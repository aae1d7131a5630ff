"""Sweeps and Monte Carlo over scenario fields (``lift-drake sweep``).

A ``SweepSpec`` names a base scenario and the fields to vary by dotted
path (``lift.inertia.load_mass``, ``lift.control.proportional_gain``, any
number field of a ``Scenario``), each as a list of values, a grid range or
a seeded random distribution; ``mode: grid`` runs their full product,
``mode: random`` draws ``samples`` cases (a list or a range is then drawn
from uniformly).

Execution: one code path for every backend, futures and ``as_completed``
over batches of cases (``batches``: a scheduler's per-task cost is paid
once per batch):
a local process pool (``concurrent.futures``, one worker per core, each
ending with its parent), a ``dask.distributed.LocalCluster`` of N workers,
or an existing Dask scheduler. Every worker keeps one built diagram per
structure and runs each case by setting its parameters in the context
(``simulation._reusing_simulate``).

Results stream to ``results.csv`` as cases finish (one row per case: its
inputs, the metrics of Tables 8-9, peak force, peak tilt, largest closure
gap, wall time, status and error), and each case's downsampled h(t), F(t)
to ``series/<case>.npz``; ``--resume`` reads the rows already written and
runs only the others. A case that fails (diverges, collapses) is a row
with status ``failed`` and its reason; the sweep goes on. At the end:
``summary.md`` (the worst cases), the envelope of h(t) and F(t), the
histograms of overshoot and peak force, and for a two-field grid a heat
map.

The cases run at the base scenario's settings but three: the spec's
duration (if given), its output period (10 ms) and its integration
accuracy (1e-6 for a continuous model: ``SweepSpec.accuracy``).
"""

import copy
import csv
import dataclasses
import io
import itertools
import math
import os
import sys
import time
import typing
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from lift_drake.errors import RunError, UserError, check_choice

MODES = ("grid", "random")
DISTRIBUTIONS = ("uniform", "normal")
SERIES_POINTS = 501
"""Samples of h(t) and F(t) kept per case for the envelope."""
METRICS = ("rise_time", "maximum_overshoot", "settling_time",
           "steady_state_error", "peak_force", "peak_tilt",
           "max_constraint_violation", "wall_time")


@dataclass
class GridRange:
    """``num`` evenly spaced values from ``start`` to ``stop``."""

    start: float = 0.0
    stop: float = 1.0
    num: int = 2


@dataclass
class Distribution:
    """A random distribution: uniform on [low, high] or normal."""

    kind: str = "uniform"
    low: float = 0.0
    high: float = 1.0
    mean: float = 0.0
    std: float = 1.0


@dataclass
class SweepField:
    """One varied field: exactly one of values, range, distribution."""

    path: str = ""
    """Dotted path of a number field of the scenario."""
    values: typing.Optional[list[float]] = None
    range: typing.Optional[GridRange] = None
    distribution: typing.Optional[Distribution] = None


@dataclass
class SweepSpec:
    """What ``lift-drake sweep`` runs (YAML)."""

    name: str = "sweep"
    base: str = "A1"
    """The scenario the cases vary (a named one or a YAML file, relative
    to the spec's folder)."""
    fields: list[SweepField] = field(default_factory=list)
    mode: str = "grid"
    """'grid': every combination; 'random': ``samples`` draws."""
    samples: int = 100
    seed: int = 0
    """The random draws' seed: the same spec gives the same cases."""
    duration: typing.Optional[float] = None
    """s; None: the base scenario's."""
    output_period: float = 0.01
    """s: the sampling of each case's metrics (Table 7's 1 ms is not
    needed for them; the envelope keeps SERIES_POINTS samples)."""
    accuracy: typing.Optional[float] = 1e-6
    """The integrator's relative accuracy in every case of a continuous
    model (None: the base scenario's; the SAP plant's fixed step is not
    affected). A sweep's metrics do not need Table 7's 1e-8: over 200
    random cases of the paper's lift (0-2500 kg, f_n about 5 Hz) those at
    1e-6 equal those at 1e-8 to 4.3e-7 %-points of overshoot, 1e-6 s of
    rise and settling time, and the same peak force, at two thirds of the
    cost; h(t) lies within 2.6e-6 m (``tests/test_sweep.py`` checks a few
    cases)."""
    heatmap: str = "maximum_overshoot"
    """The metric (a column of METRICS) that a grid of two varied fields
    maps over them in heatmap.png."""

    def validate(self) -> "SweepSpec":
        check_choice("mode", self.mode, MODES)
        check_choice("heatmap", self.heatmap, METRICS)
        if self.accuracy is not None and (
                isinstance(self.accuracy, bool)
                or not isinstance(self.accuracy, (int, float))
                or not 0 < self.accuracy < 1):
            raise UserError(f"accuracy = {self.accuracy!r} is invalid: must "
                            "lie in (0, 1), or be null for the base "
                            "scenario's")
        if not self.fields:
            raise UserError("fields is empty: a sweep varies at least one "
                            "field")
        for k, f in enumerate(self.fields):
            given = [name for name in ("values", "range", "distribution")
                     if getattr(f, name) is not None]
            if len(given) != 1:
                raise UserError(
                    f"fields[{k}] ({f.path!r}) gives "
                    f"{', '.join(given) or 'nothing'}: give exactly one of "
                    "values, range, distribution")
            if f.values is not None and not f.values:
                raise UserError(f"fields[{k}].values is empty")
            if f.range is not None and not (isinstance(f.range.num, int)
                                            and f.range.num >= 1):
                raise UserError(f"fields[{k}].range.num = {f.range.num!r} "
                                "is invalid: must be a whole number >= 1")
            if f.distribution is not None:
                check_choice(f"fields[{k}].distribution.kind",
                             f.distribution.kind, DISTRIBUTIONS)
                if self.mode == "grid":
                    raise UserError(
                        f"fields[{k}] ({f.path!r}) is a distribution: "
                        "draw it with mode: random")
        if self.mode == "random" and not (isinstance(self.samples, int)
                                          and self.samples >= 1):
            raise UserError(f"samples = {self.samples!r} is invalid: must "
                            "be a whole number >= 1")
        return self


# --- cases ---------------------------------------------------------------

def set_path(scenario, path: str, value: float) -> None:
    """Sets the number field at dotted ``path`` of ``scenario``; a
    one-line error names a path that is not one."""
    obj, parts = scenario, path.split(".")
    for depth, part in enumerate(parts):
        if not dataclasses.is_dataclass(obj):
            where = ".".join(parts[:depth])
            raise UserError(f"sweep field {path!r}: {where} is not a group "
                            "of fields")
        names = [f.name for f in dataclasses.fields(obj)]
        if part not in names:
            where = ".".join(parts[:depth]) or "the scenario"
            raise UserError(f"sweep field {path!r} does not exist: {where} "
                            f"has {', '.join(names)}")
        if depth == len(parts) - 1:
            current = getattr(obj, part)
            if current is not None and (isinstance(current, bool) or
                                        not isinstance(current,
                                                       (int, float))):
                raise UserError(f"sweep field {path!r} is not a number "
                                f"(it is {current!r})")
            # A whole-number field (the stages) keeps its type.
            keep_int = isinstance(current, int) and float(value).is_integer()
            setattr(obj, part, int(value) if keep_int else float(value))
        else:
            obj = getattr(obj, part)
            if obj is None:
                raise UserError(f"sweep field {path!r}: "
                                f"{'.'.join(parts[:depth + 1])} is not set "
                                "in the base scenario")


def _grid_values(f: SweepField) -> list:
    if f.values is not None:
        return list(f.values)
    # 12 digits: linspace's round-off (0.20000000000000007) is noise.
    return [float(f"{v:.12g}") for v in np.linspace(
        f.range.start, f.range.stop, f.range.num)]


def _draw(f: SweepField, rng, n: int) -> np.ndarray:
    if f.values is not None:
        return rng.choice(np.asarray(f.values, float), size=n)
    if f.range is not None:
        return rng.uniform(f.range.start, f.range.stop, size=n)
    d = f.distribution
    if d.kind == "uniform":
        return rng.uniform(d.low, d.high, size=n)
    return rng.normal(d.mean, d.std, size=n)


def case_inputs(spec: SweepSpec) -> list[dict]:
    """Each case's {path: value}, in case order."""
    paths = [f.path for f in spec.fields]
    if spec.mode == "grid":
        return [dict(zip(paths, map(float, combo))) for combo in
                itertools.product(*(_grid_values(f) for f in spec.fields))]
    rng = np.random.default_rng(spec.seed)
    draws = [_draw(f, rng, spec.samples) for f in spec.fields]
    return [{p: float(d[k]) for p, d in zip(paths, draws)}
            for k in range(spec.samples)]


def load_sweep_spec(name_or_path) -> tuple[SweepSpec, Path]:
    """A SweepSpec from a YAML file or a shipped one by name, and the
    folder its relative paths start from."""
    from lift_drake.io import load_named_yaml
    from lift_drake.paths import SCENARIO_DIR

    spec, path = load_named_yaml(SweepSpec, name_or_path,
                                 SCENARIO_DIR / "sweeps", "sweep")
    return spec.validate(), path.parent


def base_scenario(spec: SweepSpec, folder: Path):
    from lift_drake.scenario import load_scenario

    scenario = load_scenario(spec.base, folder)
    changes = {"output_period": spec.output_period}
    if spec.duration is not None:
        changes["duration"] = spec.duration
    if spec.accuracy is not None:
        simulator = copy.copy(scenario.simulator)
        simulator.accuracy = spec.accuracy
        changes["simulator"] = simulator
    return scenario.replace(**changes).validate()


def named_cases(spec: SweepSpec) -> dict:
    """Case name -> its {path: value}, in case order."""
    return {f"case{k:05d}": values
            for k, values in enumerate(case_inputs(spec))}


def make_case(base, name: str, inputs: dict):
    """The validated scenario of case ``name``: ``base`` with the case's
    field values."""
    scenario = base.replace(name=name)
    for path, value in inputs.items():
        set_path(scenario, path, value)
    return scenario.validate()


def check_cases(base, cases: dict) -> None:
    """Builds every case once, so that a bad value is a one-line error
    naming the case and the field before any case runs."""
    for name, inputs in cases.items():
        try:
            make_case(base, name, inputs)
        except UserError as e:
            raise UserError(f"{name} ({inputs}): {e}") from None


# --- one case, in a worker -------------------------------------------------

_BASES = {}
"""A worker's parsed base scenarios, by their YAML text."""


def case_scenario(base_text: str, name: str, inputs: dict):
    """The case ``name``: the base scenario (YAML, parsed once per
    worker: a parse costs more than a minimal-model run's integration)
    with the case's field values."""
    from pydrake.common.yaml import yaml_load_typed

    from lift_drake.scenario import Scenario

    if base_text not in _BASES:
        _BASES.clear()
        _BASES[base_text] = yaml_load_typed(schema=Scenario, data=base_text)
    return make_case(_BASES[base_text], name, inputs)


def run_case(job: tuple) -> dict:
    """Worker: (base scenario YAML, case name, {path: value}) in; the
    case's row (metrics, status) and downsampled series out (plain data
    for any executor)."""
    from lift_drake.metrics import run_metrics
    from lift_drake.simulation import _reusing_simulate

    scenario = case_scenario(*job)
    start = time.perf_counter()
    row = {name: math.nan for name in METRICS}
    try:
        result = _reusing_simulate(scenario)
    except RunError as e:
        row.update(status="failed", error=" ".join(str(e).split()),
                   wall_time=time.perf_counter() - start)
        return {"case": scenario.name, "row": row, "series": None}
    m = run_metrics(result)
    force = result.lift_force
    row.update(rise_time=m.rise_time, maximum_overshoot=m.maximum_overshoot,
               settling_time=m.settling_time,
               steady_state_error=m.steady_state_error,
               peak_force=float(np.max(np.abs(force))),
               peak_tilt=(float(np.max(np.abs(result["platform_tilt"])))
                          if "platform_tilt" in result.signals
                          else math.nan),
               max_constraint_violation=(
                   math.nan if m.max_constraint_violation is None
                   else m.max_constraint_violation),
               wall_time=time.perf_counter() - start, status="ok",
               error="")
    stride = max(1, math.ceil(len(result.time) / SERIES_POINTS))
    series = {"t": result.time[::stride], "h": result["h"][::stride],
              "force": force[::stride]}
    return {"case": scenario.name, "row": row, "series": series}


def run_batch(jobs: list) -> list:
    """Worker: several cases (``run_case``) in one task, so that a
    scheduler's per-task cost (a few ms for Dask) is paid once for them."""
    return [run_case(job) for job in jobs]


MAX_BATCH = 64
"""Cases per task at most: a scheduler's per-task cost (a few ms for
Dask) is paid once for them (Dask's overhead on 1,000 minimal cases: 12 %
at 16 a task, 4 % at 64), and results stream every few seconds."""


def batches(items: list, workers: int) -> list:
    """``items`` in chunks of decreasing size (guided scheduling): each a
    quarter of one worker's share of what is left (an eighth of it for two
    workers), at most MAX_BATCH, at least 1, so that the last chunks, which decide when the last worker ends,
    are short (equal chunks of 64 minimal cases left a worker idle for up
    to one chunk, 1.5 s of a 12 s sweep)."""
    chunks, k, share = [], 0, 4 * max(1, workers)
    while k < len(items):
        size = max(1, min(MAX_BATCH, (len(items) - k) // share))
        chunks.append(items[k:k + size])
        k += size
    return chunks


# --- executors -------------------------------------------------------------

class LocalExecutor:
    """A process pool whose workers end with their parent."""

    def __init__(self, jobs: int):
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        from lift_drake.simulation import _watch_parent

        self.pool = ProcessPoolExecutor(
            max_workers=jobs, mp_context=multiprocessing.get_context("spawn"),
            initializer=_watch_parent, initargs=(os.getpid(),))
        self.label = f"a local pool of {jobs} processes"
        self.workers = jobs

    def submit(self, function, argument):
        return self.pool.submit(function, argument)

    @staticmethod
    def as_completed(futures):
        from concurrent.futures import as_completed

        return as_completed(futures)

    def close(self, cancel: bool = False):
        from lift_drake.simulation import _stop_pool

        if cancel:
            _stop_pool(self.pool)
        else:
            self.pool.shutdown()


class DaskExecutor:
    """A Dask client: of a LocalCluster it starts (``workers``) or of an
    existing scheduler (``address``)."""

    def __init__(self, workers: int | None = None,
                 address: str | None = None):
        try:
            from dask.distributed import Client, LocalCluster
        except ImportError:
            raise UserError(
                "Dask is not installed: pip install 'lift_drake[cluster]' "
                "(dask.distributed) to run on a Dask cluster") from None
        self.cluster = None
        if address is None:
            import dask

            # No dashboard, so none of its diagnostics: the workers'
            # statistical profiler (a stack sample every 10 ms), the system
            # monitors and the event loops' 20 ms health ticks take cores
            # the cases need (the LocalCluster's overhead on 1,000 minimal
            # cases on 2 cores: ~10 % with them, ~6 % without).
            with dask.config.set({
                    "distributed.worker.profile.enabled": False,
                    "distributed.admin.system-monitor.interval": "5s",
                    "distributed.admin.tick.interval": "1s"}):
                self.cluster = LocalCluster(
                    n_workers=workers, threads_per_worker=1, processes=True,
                    dashboard_address=None)
                self.client = Client(self.cluster)
            self.label = f"a Dask LocalCluster of {workers} workers"
            self.workers = workers
        else:
            try:
                self.client = Client(address, timeout=10)
            except (OSError, TimeoutError) as e:
                raise UserError(f"--scheduler {address}: cannot connect "
                                f"({' '.join(str(e).split())})") from None
            self.label = f"the Dask scheduler at {address}"
            self.workers = max(1, len(self.client.scheduler_info().get(
                "workers", {})))

    def submit(self, function, argument):
        return self.client.submit(function, argument, pure=False)

    @staticmethod
    def as_completed(futures):
        from dask.distributed import as_completed

        return as_completed(futures)

    def close(self, cancel: bool = False):
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


class _Deferred:
    """A case run when its result is asked for (``SerialExecutor``)."""

    def __init__(self, function, argument):
        self.function, self.argument = function, argument

    def result(self):
        return self.function(self.argument)


class SerialExecutor:
    """In this process (``jobs = 1``), one case after the other, each
    run as its row is about to be written: the same interface."""

    label = "this process"
    workers = 1

    def submit(self, function, argument):
        return _Deferred(function, argument)

    @staticmethod
    def as_completed(futures):
        return iter(futures)

    def close(self, cancel: bool = False):
        pass


# --- the results folder ----------------------------------------------------

def columns(spec: SweepSpec) -> list[str]:
    return ["case", *(f.path for f in spec.fields), *METRICS, "status",
            "error"]


def read_rows(path: Path, expected: list[str]) -> list[dict]:
    """The complete rows of a results.csv (a row cut short by a kill is
    dropped, and the file truncated to the rows kept)."""
    if not path.is_file():
        return []
    text = path.read_text()
    if not text.endswith("\n"):
        text = text[:text.rfind("\n") + 1]
        path.write_text(text)
    reader = csv.DictReader(io.StringIO(text))
    if reader.fieldnames != expected:
        raise UserError(f"{path} has the columns {reader.fieldnames}, not "
                        "this sweep's: give another --out")
    return list(reader)


def _format(value) -> str:
    if isinstance(value, float):
        return repr(value)
    return str(value)


class Progress:
    """A progress line on stderr: cases done, rate, ETA."""

    def __init__(self, total: int, done: int):
        self.total, self.start_done = total, done
        self.done = done
        self.start = time.perf_counter()
        self.tty = sys.stderr.isatty()
        self.last = 0.0

    def update(self, failed: int) -> None:
        self.done += 1
        elapsed = time.perf_counter() - self.start
        rate = (self.done - self.start_done) / elapsed if elapsed else 0.0
        eta = (self.total - self.done) / rate if rate else math.inf
        width = 30
        filled = int(width * self.done / self.total)
        line = (f"[{'#' * filled}{'.' * (width - filled)}] {self.done}/"
                f"{self.total} cases, {rate:.1f}/s, ETA {eta:.0f} s"
                + (f", {failed} failed" if failed else ""))
        now = time.perf_counter()
        if self.tty:
            print("\r" + line, end="", file=sys.stderr, flush=True)
        elif now - self.last > 5 or self.done == self.total:
            print(line, file=sys.stderr, flush=True)
            self.last = now

    def close(self):
        if self.tty:
            print(file=sys.stderr)


def run_sweep(spec: SweepSpec, folder, out, executor=None,
              resume: bool = False, progress: bool = True) -> list[dict]:
    """Runs the sweep into ``out`` (see the module docstring) and returns
    every row, in case order."""
    from pydrake.common.yaml import yaml_dump_typed

    from lift_drake.io import write_bytes_atomic, write_text_atomic

    spec.validate()
    out = Path(out)
    base = base_scenario(spec, Path(folder))
    inputs = named_cases(spec)
    check_cases(base, inputs)
    header = columns(spec)
    results = out / "results.csv"
    spec_text = yaml_dump_typed(spec)
    if results.exists() and not resume:
        raise UserError(f"{out} already holds a sweep: --resume to finish "
                        "it, or give another --out")
    if resume and (out / "spec.yaml").is_file() and \
            (out / "spec.yaml").read_text() != spec_text:
        raise UserError(f"{out} holds a different sweep (its spec.yaml "
                        "differs): give another --out")
    out.mkdir(parents=True, exist_ok=True)
    (out / "series").mkdir(exist_ok=True)
    write_text_atomic(out / "spec.yaml", spec_text)
    done = {row["case"]: row for row in read_rows(results, header)}
    todo = [name for name in inputs if name not in done]
    if resume and done:
        print(f"resuming: {len(done)} of {len(inputs)} cases done, "
              f"{len(todo)} to run", file=sys.stderr)
    executor = executor or SerialExecutor()
    bar = Progress(len(inputs), len(done)) if progress else None
    failed = sum(row["status"] != "ok" for row in done.values())
    new_file = not results.exists()
    with open(results, "a", newline="") as stream:
        writer = csv.writer(stream)
        if new_file:
            writer.writerow(header)
            stream.flush()
        base_text = yaml_dump_typed(base)
        jobs = [(base_text, name, inputs[name]) for name in todo]
        futures = [executor.submit(run_batch, batch)
                   for batch in batches(jobs, executor.workers)]
        answers = (answer for future in executor.as_completed(futures)
                   for answer in future.result())
        try:
            for answer in answers:
                case, row = answer["case"], answer["row"]
                if answer["series"] is not None:
                    buffer = io.BytesIO()
                    np.savez(buffer, **answer["series"])
                    write_bytes_atomic(out / "series" / f"{case}.npz",
                                       buffer.getvalue())
                values = {"case": case, **inputs[case], **row}
                writer.writerow([_format(values[c]) for c in header])
                stream.flush()
                done[case] = {c: _format(values[c]) for c in header}
                failed += row["status"] != "ok"
                if bar:
                    bar.update(failed)
        except BaseException:
            executor.close(cancel=True)
            raise
    executor.close()
    if bar:
        bar.close()
    rows = [done[name] for name in inputs]
    write_report(spec, rows, out)
    return rows


# --- the report -----------------------------------------------------------

def _numbers(rows, name):
    return np.array([float(r[name]) for r in rows])


def write_report(spec: SweepSpec, rows: list[dict], out: Path) -> None:
    """summary.md, envelope.png, histograms.png and, for a two-field grid,
    heatmap.png."""
    from lift_drake.figures import save_figure
    from lift_drake.io import write_text_atomic

    ok = [r for r in rows if r["status"] == "ok"]
    lines = [f"# Sweep {spec.name}: {len(rows)} cases, {len(ok)} ok, "
             f"{len(rows) - len(ok)} failed", ""]
    paths = [f.path for f in spec.fields]
    tables = [("maximum_overshoot", "overshoot (%)"),
              ("peak_force", "peak force (N)"),
              ("settling_time", "settling time (s)")]
    if np.isfinite(_numbers(ok, "peak_tilt")).any():
        tables.append(("peak_tilt", "peak platform tilt (rad)"))
    for metric, label in tables:
        lines += [f"## The worst cases by {label}", "",
                  "| case | " + " | ".join(paths) + f" | {label} |",
                  "|---|" + "---|" * (len(paths) + 1)]
        worst = sorted(ok, key=lambda r: -float(r[metric])
                       if not math.isnan(float(r[metric])) else -math.inf)
        for r in worst[:5]:
            lines.append(f"| {r['case']} | " + " | ".join(
                f"{float(r[p]):.6g}" for p in paths)
                + f" | {float(r[metric]):.6g} |")
        lines.append("")
    failures = [r for r in rows if r["status"] != "ok"]
    if failures:
        lines += ["## Failed cases", "", "| case | " + " | ".join(paths)
                  + " | reason |", "|---|" + "---|" * (len(paths) + 1)]
        for r in failures:
            lines.append(f"| {r['case']} | " + " | ".join(
                f"{float(r[p]):.6g}" for p in paths) + f" | {r['error']} |")
    write_text_atomic(out / "summary.md", "\n".join(lines) + "\n")
    if not ok:
        return
    save_figure(envelope_figure(ok, out), out / "envelope.png")
    save_figure(histogram_figure(ok), out / "histograms.png")
    varied = varied_fields(spec)
    if spec.mode == "grid" and len(varied) == 2:
        save_figure(heatmap_figure(varied, ok, spec.heatmap),
                    out / "heatmap.png")


def varied_fields(spec: SweepSpec) -> list[str]:
    """The paths of the fields that take more than one value (a field of
    one value sets it for every case)."""
    return [f.path for f in spec.fields
            if f.distribution is not None or len(_grid_values(f)) > 1]


def envelope_figure(rows, out: Path):
    """Min/max band and median of h(t) and F(t) over the cases."""
    import matplotlib.pyplot as plt

    series = [np.load(out / "series" / f"{r['case']}.npz") for r in rows]
    t = series[0]["t"]
    figure, axes = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
    for axis, key, scale, label in ((axes[0], "h", 1.0, "h (m)"),
                                    (axes[1], "force", 1e-3, "F (kN)")):
        values = np.array([np.interp(t, s["t"], s[key]) for s in series])
        axis.fill_between(t, values.min(axis=0) * scale,
                          values.max(axis=0) * scale, alpha=0.3,
                          label="min-max")
        axis.plot(t, np.median(values, axis=0) * scale, label="median")
        axis.set_ylabel(label)
        axis.grid(True, alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[0].set_title(f"envelope over {len(rows)} cases", fontsize=10)
    axes[1].set_xlabel("t (s)")
    figure.tight_layout()
    return figure


def histogram_figure(rows):
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(1, 2, figsize=(9, 3.5))
    for axis, key, scale, label in (
            (axes[0], "maximum_overshoot", 1.0, "overshoot (%)"),
            (axes[1], "peak_force", 1e-3, "peak force (kN)")):
        axis.hist(_numbers(rows, key) * scale, bins=20)
        axis.set_xlabel(label)
        axis.set_ylabel("cases")
    figure.tight_layout()
    return figure


def heatmap_figure(paths: list[str], rows, metric: str):
    """``metric`` over the grid of the two fields ``paths``."""
    import matplotlib.pyplot as plt

    x_path, y_path = paths
    xs = sorted({float(r[x_path]) for r in rows})
    ys = sorted({float(r[y_path]) for r in rows})
    grid = np.full((len(ys), len(xs)), np.nan)
    for r in rows:
        grid[ys.index(float(r[y_path])), xs.index(float(r[x_path]))] = \
            float(r[metric])
    figure, axis = plt.subplots(figsize=(6, 4.5))
    image = axis.imshow(grid, origin="lower", aspect="auto",
                        extent=(0, len(xs), 0, len(ys)))
    axis.set_xticks(np.arange(len(xs)) + 0.5, [f"{x:.3g}" for x in xs],
                    rotation=45, fontsize=7)
    axis.set_yticks(np.arange(len(ys)) + 0.5, [f"{y:.3g}" for y in ys],
                    fontsize=7)
    axis.set_xlabel(x_path)
    axis.set_ylabel(y_path)
    figure.colorbar(image, label=metric)
    figure.tight_layout()
    return figure
