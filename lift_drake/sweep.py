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
import re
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
MAX_CASES = 1_000_000
"""The most cases one sweep runs: about 12 GiB of series and 3 hours of
minimal-model cases on 2 cores; the case table of the parent process
holds about 1 kB per case."""
METRICS = ("rise_time", "maximum_overshoot", "settling_time",
           "steady_state_error", "peak_force", "peak_tilt",
           "max_constraint_violation", "min_tip_margin", "wall_time")
METRIC_LABELS = {"rise_time": "rise time (s)",
                 "maximum_overshoot": "maximum overshoot (%)",
                 "settling_time": "settling time (s)",
                 "steady_state_error": "steady-state error (m)",
                 "peak_force": "peak force on the lift (N)",
                 "peak_tilt": "peak platform tilt (rad)",
                 "max_constraint_violation": "max constraint violation (m)",
                 "min_tip_margin": "smallest tip margin on wheels (m)",
                 "wall_time": "wall time of the case (s)"}
"""How figures name each of METRICS, with its unit."""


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
        from lift_drake.outputs import check_name

        check_name("name", self.name)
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
            if f.values is not None:
                if not f.values:
                    raise UserError(f"fields[{k}].values is empty")
                if len(f.values) > MAX_CASES:
                    raise UserError(
                        f"fields[{k}].values holds {len(f.values):,} values:"
                        f" a sweep runs at most {MAX_CASES:,} cases")
                for j, value in enumerate(f.values):
                    _check_finite(f"fields[{k}].values[{j}]", value)
            if f.range is not None:
                _check_finite(f"fields[{k}].range.start", f.range.start)
                _check_finite(f"fields[{k}].range.stop", f.range.stop)
                if not (isinstance(f.range.num, int)
                        and 1 <= f.range.num <= MAX_CASES):
                    raise UserError(
                        f"fields[{k}].range.num = {f.range.num!r} is "
                        f"invalid: must be a whole number from 1 to "
                        f"{MAX_CASES:,}")
            if f.distribution is not None:
                d, where = f.distribution, f"fields[{k}].distribution"
                check_choice(f"{where}.kind", d.kind, DISTRIBUTIONS)
                if self.mode == "grid":
                    raise UserError(
                        f"fields[{k}] ({f.path!r}) is a distribution: "
                        "draw it with mode: random")
                if d.kind == "uniform":
                    _check_finite(f"{where}.low", d.low)
                    _check_finite(f"{where}.high", d.high)
                    if not d.low <= d.high:
                        raise UserError(
                            f"{where}.high = {d.high!r} is invalid: must be "
                            f">= low = {d.low!r}")
                else:
                    _check_finite(f"{where}.mean", d.mean)
                    _check_finite(f"{where}.std", d.std)
                    if not d.std >= 0:
                        raise UserError(
                            f"{where}.std = {d.std!r} is invalid: must be a "
                            "finite number >= 0")
        if self.mode == "random" and not (
                isinstance(self.samples, int)
                and 1 <= self.samples <= MAX_CASES):
            raise UserError(f"samples = {self.samples!r} is invalid: must "
                            f"be a whole number from 1 to {MAX_CASES:,}")
        cases = self.case_count()
        if cases > MAX_CASES:
            raise UserError(
                f"the grid's {' x '.join(str(_value_count(f)) for f in self.fields)}"
                f" = {cases:,} cases are too many: a sweep runs at most "
                f"{MAX_CASES:,} (split it into several sweeps)")
        return self

    def case_count(self) -> int:
        """How many cases the sweep runs (without listing them)."""
        if self.mode == "random":
            return self.samples
        return math.prod(_value_count(f) for f in self.fields)


def _check_finite(name: str, value) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(value):
        raise UserError(f"{name} = {value!r} is invalid: must be a finite "
                        "number")


def _value_count(f: SweepField) -> int:
    """The number of grid values of a field (values or range.num)."""
    return len(f.values) if f.values is not None else f.range.num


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


CHECKED_CASES = 200
"""How many cases ``check_cases`` builds before a sweep starts: every
case of a small sweep; of a larger one the cases that hold each field's
extreme values and a spread of the others (a validation costs about
1 ms: 100,000 cases took 79 s before the first one ran). A bad case
beyond those fails as a row with its reason."""


def check_cases(base, cases: dict) -> None:
    """Builds the cases a bad value most likely shows in (CHECKED_CASES:
    all of a small sweep), so that a bad value is a one-line error naming
    the case and the field before any case runs."""
    names = list(cases)
    if len(names) > CHECKED_CASES:
        chosen = set(names[::max(1, len(names)
                                     // max(1, CHECKED_CASES // 2))])
        for path in next(iter(cases.values())):
            values = [cases[n][path] for n in names]
            chosen.add(names[int(np.argmin(values))])
            chosen.add(names[int(np.argmax(values))])
        names = [n for n in names if n in chosen]
    for name in names:
        inputs = cases[name]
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

    start = time.perf_counter()
    row = {name: math.nan for name in METRICS}
    try:
        scenario = case_scenario(*job)
        result = _reusing_simulate(scenario)
    except (Exception, SystemExit) as e:
        # One case must never end the sweep: whatever it raised (a run
        # that failed, a value the up-front check did not build, a bug)
        # is its row's reason.
        reason = " ".join(str(e).split()) or type(e).__name__
        if not isinstance(e, (RunError, UserError)):
            reason = f"{type(e).__name__}: {reason}"
        row.update(status="failed", error=reason,
                   wall_time=time.perf_counter() - start)
        return {"case": job[1], "row": row, "series": None}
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
               min_tip_margin=(math.nan if m.chassis is None
                               else m.chassis.smallest_tip_margin),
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
            self.pool.shutdown()     # a second close does nothing


SCHEDULER_ADDRESS = re.compile(
    r"(tcp|tls)://(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9.-]+):([0-9]{1,5})")
CONNECT_TIMEOUT = 5.0
"""s to open a connection to a Dask scheduler."""
GREETING_TIMEOUT = 3.0
"""s for the scheduler's handshake: a Dask scheduler sends its own the
moment it accepts a connection (``distributed.comm``)."""


def check_scheduler_address(address: str) -> None:
    """Raises a one-line UserError unless ``address`` is a Dask scheduler:
    the form tcp://HOST:PORT (or tls://), a connection within
    CONNECT_TIMEOUT, and a greeting within GREETING_TIMEOUT that is a Dask
    handshake (a length-prefixed msgpack frame naming its compression).
    Says what answered otherwise: nothing (an HTTP server waits for a
    request), or the first bytes of another protocol's banner, which Dask
    would read as a frame length (an allocation of exbibytes)."""
    import socket
    import struct

    match = SCHEDULER_ADDRESS.fullmatch(address or "")
    if match is None:
        raise UserError(f"--scheduler {address!r} is invalid: must be "
                        "tcp://HOST:PORT (or tls://HOST:PORT), e.g. "
                        "tcp://10.0.0.5:8786")
    scheme, host, port = match.groups()
    port = int(port)
    if not 1 <= port <= 65535:
        raise UserError(f"--scheduler {address}: port {port} is invalid: "
                        "must lie in 1-65535")
    if scheme == "tls":
        return          # the greeting comes only after the TLS handshake
    try:
        connection = socket.create_connection((host.strip("[]"), port),
                                              timeout=CONNECT_TIMEOUT)
    except OSError as e:
        reason = "timed out" if isinstance(e, TimeoutError) else \
            (e.strerror or str(e))
        raise UserError(f"--scheduler {address}: cannot connect ({reason}"
                        f", within {CONNECT_TIMEOUT:g} s)") from None
    with connection:
        connection.settimeout(GREETING_TIMEOUT)
        try:
            greeting = connection.recv(256)
        except TimeoutError:
            raise UserError(
                f"--scheduler {address}: the server accepted the connection "
                f"but sent nothing in {GREETING_TIMEOUT:g} s; a Dask "
                "scheduler greets at once, so this is not one (an HTTP "
                "server?)") from None
        except OSError as e:
            raise UserError(f"--scheduler {address}: the connection failed "
                            f"({e.strerror or e})") from None
    if len(greeting) >= 16:
        total, frames = struct.unpack("<QQ", greeting[:16])
        if 8 <= total <= 1 << 20 and 1 <= frames <= 16 and \
                b"compression" in greeting:
            return
    if not greeting:
        raise UserError(f"--scheduler {address}: the server closed the "
                        "connection without a word: not a Dask scheduler")
    shown = "".join(c if c.isprintable() else "." for c in
                    greeting[:40].decode("latin-1"))
    raise UserError(f"--scheduler {address}: the server is not a Dask "
                    f"scheduler: it sent {shown!r} instead of a Dask "
                    "handshake")


def sweep_settings(spec: SweepSpec, folder) -> str:
    """What the sweep's cases run on: the base's model and its time step
    (the SAP plant) or the accuracy they are integrated at."""
    from lift_drake.models import model_class

    base = base_scenario(spec, Path(folder))
    model = model_class(base.model)
    if model.is_discrete:
        return (f"{model.label}, time step {base.plant.time_step:g} s")
    return (f"{model.label}, accuracy {base.simulator.accuracy:g}"
            + (" (the base scenario's)" if spec.accuracy is None else ""))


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
        """Closes the client (and the cluster it started); again: nothing."""
        if self.client is None:
            return
        self.client.close()
        self.client = None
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


def read_rows(out, expected: list[str]) -> list[dict]:
    """The complete rows of the results.csv of the open output folder
    ``out`` (a row cut short by a kill is dropped, and the file rewritten,
    atomically, with the rows kept)."""
    path = out.path / "results.csv"
    if not path.is_file():
        return []
    text = path.read_text()
    if not text.endswith("\n"):
        text = text[:text.rfind("\n") + 1]
        out.write_text("results.csv", text)
    reader = csv.DictReader(io.StringIO(text))
    if reader.fieldnames != expected:
        raise UserError(f"{path} has the columns {reader.fieldnames}, not "
                        "this sweep's: give another --out")
    return list(reader)


def _format(value) -> str:
    if isinstance(value, float):
        return repr(value)
    return str(value)


def duration_text(seconds: float) -> str:
    """'45 s', '12 min', '3.2 h', '4.1 days'."""
    if not math.isfinite(seconds):
        return "an unknown time"
    for unit, size in (("days", 86400.0), ("h", 3600.0), ("min", 60.0)):
        if seconds >= 2 * size:
            return f"{seconds / size:.2g} {unit}"
    return f"{seconds:.0f} s"


class Progress:
    """A progress line on stderr: cases done, rate (cases per second, or
    seconds per case when slower than one a second), ETA."""

    def __init__(self, total: int, done: int):
        self.total, self.start_done = total, done
        self.done = done
        self.start = time.perf_counter()
        self.tty = sys.stderr.isatty()
        self.last = 0.0

    def update(self, failed: int) -> None:
        self.done += 1
        elapsed = time.perf_counter() - self.start
        ran = self.done - self.start_done
        rate = ran / elapsed if elapsed else 0.0
        eta = (self.total - self.done) / rate if rate else math.inf
        width = 30
        filled = int(width * self.done / self.total)
        speed = (f"{rate:.1f} cases/s" if rate >= 1 else
                 f"{elapsed / ran:.1f} s/case" if ran else "")
        line = (f"[{'#' * filled}{'.' * (width - filled)}] {self.done}/"
                f"{self.total} cases, {speed}, ETA {duration_text(eta)}"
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


SERIES_BYTES = 3 * SERIES_POINTS * 8 + 800
"""Disk per case: its series file (t, h, F of SERIES_POINTS samples and
the npz's own headers) and its row of results.csv."""


@dataclass
class SweepEstimate:
    """What a sweep will cost, said before it starts."""

    cases: int
    to_run: int
    wall_time: float
    """s of wall clock on the executor's workers (the models' expected
    cost: a rough figure)."""
    disk: int
    """bytes of results."""

    def text(self, executor_label: str) -> str:
        return (f"{self.cases:,} cases ({self.to_run:,} to run) on "
                f"{executor_label}: about {duration_text(self.wall_time)} of "
                f"wall clock and {self.disk / 2**20:,.1f} MiB of disk")


def estimate(spec: SweepSpec, base, to_run: int, workers: int) -> \
        SweepEstimate:
    """The sweep's cost before it starts (``SweepEstimate``)."""
    from lift_drake.simulation import estimate_wall_time

    per_case = estimate_wall_time(base)
    return SweepEstimate(
        cases=spec.case_count(), to_run=to_run,
        wall_time=per_case * to_run / max(1, workers),
        disk=SERIES_BYTES * to_run)


def run_sweep(spec: SweepSpec, folder, out, executor=None,
              resume: bool = False, progress: bool = True,
              announce=None) -> list[dict]:
    """Runs the sweep into the output folder ``out`` (module docstring;
    ``lift_drake.outputs``: a new or empty folder, or this sweep's own with
    ``resume``; locked while the sweep writes it, so a second sweep on the
    same folder waits) and returns every row, in case order.
    ``executor``: one of the executors below, or a function that makes one
    (called once the cases are checked, so that a bad case is refused
    before a cluster starts; the sweep closes it); None: this process.
    ``announce(text)`` is told the cases, time and disk before any runs
    (default: stderr when ``progress``)."""
    from pydrake.common.yaml import yaml_dump_typed

    from lift_drake.outputs import open_output

    spec.validate()
    if announce is None:
        announce = ((lambda text: print(text, file=sys.stderr, flush=True))
                    if progress else (lambda text: None))
    base = base_scenario(spec, Path(folder))
    inputs = named_cases(spec)
    check_cases(base, inputs)
    header = columns(spec)
    spec_text = yaml_dump_typed(spec)
    with open_output(out, "sweep") as folder_out:
        if (folder_out.path / "results.csv").exists() and not resume:
            raise UserError(f"{folder_out.path} already holds a sweep: "
                            "--resume to finish it, or give another --out")
        old_spec = folder_out.path / "spec.yaml"
        if resume and old_spec.is_file() and \
                old_spec.read_text() != spec_text:
            raise UserError(f"{folder_out.path} holds a different sweep (its "
                            "spec.yaml differs): give another --out")
        done = {row["case"]: row for row in read_rows(folder_out, header)}
        if executor is None:
            executor = SerialExecutor()
        elif callable(executor):
            executor = executor()
        try:
            todo = [name for name in inputs if name not in done]
            _check_disk(estimate(spec, base, len(todo), executor.workers),
                        folder_out.path, executor.label, announce)
            folder_out.write_text("spec.yaml", spec_text)
            if resume and done:
                announce(f"resuming: {len(done)} of {len(inputs)} cases "
                         f"done, {len(todo)} to run")
            jobs = [(yaml_dump_typed(base), name, inputs[name])
                    for name in todo]
            _run_cases(jobs, inputs, header, done, executor, folder_out,
                       Progress(len(inputs), len(done)) if progress
                       else None)
        finally:
            executor.close(cancel=True)
        rows = [done[name] for name in inputs]
        write_report(spec, rows, folder_out)
    return rows


def _check_disk(cost: SweepEstimate, out: Path, label: str,
                announce) -> None:
    """Says what the sweep will cost; refuses one its disk cannot hold."""
    import shutil

    announce(cost.text(label))
    free = shutil.disk_usage(out).free
    if cost.disk > free:
        raise UserError(
            f"the sweep needs about {cost.disk / 2**20:,.0f} MiB of disk "
            f"and {out} has {free / 2**20:,.0f} MiB free: give a folder on a "
            "larger disk, or fewer cases")


def _run_cases(jobs, inputs, header, done, executor, folder_out,
               bar) -> None:
    """Runs ``jobs`` on ``executor``, streaming each case's row to
    results.csv and its series to series/ as it finishes; ``done`` gets
    every row."""
    results = folder_out.path / "results.csv"
    failed = sum(row["status"] != "ok" for row in done.values())
    new_file = not results.exists()
    with open(folder_out.file("results.csv"), "a", newline="") as stream:
        writer = csv.writer(stream)
        if new_file:
            writer.writerow(header)
            stream.flush()
        futures = [executor.submit(run_batch, batch)
                   for batch in batches(jobs, executor.workers)]
        for future in executor.as_completed(futures):
            for answer in future.result():
                case, row = answer["case"], answer["row"]
                if answer["series"] is not None:
                    buffer = io.BytesIO()
                    np.savez(buffer, **answer["series"])
                    folder_out.write_bytes(f"series/{case}.npz",
                                           buffer.getvalue())
                values = {"case": case, **inputs[case], **row}
                writer.writerow([_format(values[c]) for c in header])
                stream.flush()
                done[case] = {c: _format(values[c]) for c in header}
                failed += row["status"] != "ok"
                if bar:
                    bar.update(failed)
    if bar:
        bar.close()


# --- the report -----------------------------------------------------------

def _numbers(rows, name):
    return np.array([float(r[name]) for r in rows])


def write_report(spec: SweepSpec, rows: list[dict], out) -> None:
    """summary.md, envelope.png, histograms.png and, for a two-field grid,
    heatmap.png, published together into the sweep's open output folder
    ``out``."""
    with out.transaction() as staging:
        _write_report(spec, rows, out.path, staging)


def _write_report(spec: SweepSpec, rows: list[dict], out: Path,
                  staging) -> None:
    from lift_drake.figures import save_figure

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
    staging.write_text("summary.md", "\n".join(lines) + "\n")
    if not ok:
        return
    save_figure(envelope_figure(ok, out), staging.file("envelope.png"))
    save_figure(histogram_figure(ok), staging.file("histograms.png"))
    varied = varied_fields(spec)
    if spec.mode == "grid" and len(varied) == 2:
        save_figure(heatmap_figure(varied, rows, spec.heatmap),
                    staging.file("heatmap.png"))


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
    """``metric`` over the grid of the two fields ``paths``; a failed
    case's cell is marked with what stopped it (``tipped`` or
    ``failed``)."""
    import matplotlib.pyplot as plt

    x_path, y_path = paths
    xs = sorted({float(r[x_path]) for r in rows})
    ys = sorted({float(r[y_path]) for r in rows})
    grid = np.full((len(ys), len(xs)), np.nan)
    failed = []
    for r in rows:
        i, j = ys.index(float(r[y_path])), xs.index(float(r[x_path]))
        if r["status"] == "ok":
            grid[i, j] = float(r[metric])
        else:
            failed.append((i, j, "tipped" if "tipped over" in r["error"]
                           else "failed"))
    figure, axis = plt.subplots(figsize=(6, 4.5))
    image = axis.imshow(grid, origin="lower", aspect="auto",
                        extent=(0, len(xs), 0, len(ys)))
    for i, j, what in failed:
        axis.text(j + 0.5, i + 0.5, what, ha="center", va="center",
                  fontsize=8, color="0.3")
    ok = sum(r["status"] == "ok" for r in rows)
    axis.set_xticks(np.arange(len(xs)) + 0.5, [f"{x:.3g}" for x in xs],
                    rotation=45, fontsize=7)
    axis.set_yticks(np.arange(len(ys)) + 0.5, [f"{y:.3g}" for y in ys],
                    fontsize=7)
    axis.set_xlabel(x_path)
    axis.set_ylabel(y_path)
    label = METRIC_LABELS.get(metric, metric)
    figure.colorbar(image, label=label)
    axis.set_title(f"{label[0].upper()}{label[1:]} over {ok} cases"
                   + (f" ({len(failed)} failed)" if failed else ""),
                   fontsize=10)
    figure.tight_layout()
    return figure
