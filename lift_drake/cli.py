"""The ``lift-drake`` command line::

    lift-drake campaign [--out DIR] [--duration T] [--jobs N] [--b-model M]
                        [--no-drives]
    lift-drake run SCENARIO [--model M] [--out DIR] [--meshcat] [--html FILE]
    lift-drake analyze SCENARIO [--model M] [--out DIR]   poles, margins
    lift-drake tune SPEC [--out DIR]       controller and plan for a spec
    lift-drake loads SCENARIO [--heights H ...] [--out DIR]   joint forces
    lift-drake sweep SPEC [--jobs N | --dask-local N | --scheduler ADDR]
                     [--resume] [--out DIR]
    lift-drake scenarios                   list the named scenarios
    lift-drake design [LIFT]               Section 4 design summary
    lift-drake statics [LIFT] [--heights H ...] [--out DIR]  eq. 39 and stroke
    lift-drake stability SCENARIO [--out DIR]   tipping on the chassis
    lift-drake chain SDF|A01..A04 [--duration T] [--velocity J=V ...]
                     [--point NAME=BODY:X,Y,Z ...] [--out DIR]
                                           any linkage's closed chain
    lift-drake write-sdf [LIFT] [--out FILE]

Every error a user can cause (a bad file, an invalid value) is printed as one
line ``lift-drake: error: ...`` with exit status 2.
"""

import argparse
import math
import os
import sys
import time
from contextlib import nullcontext
from pathlib import Path

from lift_drake.errors import UserError
from lift_drake.models import MODELS
from lift_drake.parameters import LiftParameters, load_lift_parameters

USER_ERRORS = (UserError,)
"""What a user's input can cause: one line, exit status 2. Anything else
is a bug and keeps its traceback."""
MODELS_CHOICES = MODELS.names()


MAX_POINTS = 10_000
"""The most heights a statics or loads table takes (--points, --heights):
a height costs up to a few ms; 1e9 of them exhausted the memory."""
MAX_JOBS = 256
"""The most worker processes a command starts (--jobs, --dask-local):
each holds its own Drake (about 200 MB); a cluster larger than that is
reached with --scheduler."""


def _whole_number(maximum: int):
    """An argparse type: a whole number from 1 to ``maximum``."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = 0
        if not 1 <= value <= maximum:
            raise argparse.ArgumentTypeError(
                f"{text!r} is invalid: must be a whole number from 1 to "
                f"{maximum:,}")
        return value
    return parse


def _positive_int(text: str) -> int:
    return _whole_number(MAX_POINTS)(text)


def _jobs(text: str) -> int:
    return _whole_number(MAX_JOBS)(text)


def _check_heights(args) -> None:
    if args.heights and len(args.heights) > MAX_POINTS:
        raise UserError(f"--heights gives {len(args.heights):,} heights: at "
                        f"most {MAX_POINTS:,}")


def _finite_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(
            f"{text!r} is invalid: must be a finite number")
    return value


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(
            f"{text!r} is invalid: must be a finite number > 0")
    return value


def _load_params(path) -> LiftParameters:
    return LiftParameters() if path is None else load_lift_parameters(path)


def _cmd_design(args) -> None:
    from lift_drake.design import design_summary

    print(design_summary(_lift_of(args.lift, args.params)).to_text())


def _lift_of(lift, params_file) -> LiftParameters:
    """The lift of a scenario (a name or a file) or of a lift parameters
    file; --params, or the paper's when neither is given."""
    return _lift_and_scenario(lift, params_file)[0]


def _lift_and_scenario(lift, params_file):
    """(the lift, the scenario it came from or None): ``_lift_of``, and
    the scenario when LIFT names one (its drive, for the sizing)."""
    from lift_drake.io import ConfigError
    from lift_drake.scenario import load_scenario

    if lift is not None and params_file is not None:
        raise UserError("give a lift or --params, not both")
    if lift is None:
        return _load_params(params_file), None
    try:
        scenario = load_scenario(lift)
        return scenario.lift, scenario
    except ConfigError as as_scenario:
        if Path(lift).suffix not in (".yaml", ".yml"):
            raise
        try:
            return load_lift_parameters(lift), None
        except ConfigError:
            raise as_scenario from None


def _cmd_statics(args) -> None:
    from lift_drake.design import statics_text
    from lift_drake.sizing import statics_rows, write_statics

    from lift_drake.sizing import drive_sizing, drive_sizing_text

    params, scenario = _lift_and_scenario(args.lift, args.params)
    _check_heights(args)
    with _output(args.out, "statics"):
        rows = statics_rows(params, args.heights, args.points)
        drive = drive_sizing(scenario, rows)
        print(f"{params.stages} stage(s), {params.actuator.type}: the force "
              "that holds the lift at rest (eq. 39, the whole lift's, all "
              "pantographs together) and the actuator's stroke")
        print(statics_text(rows, params.actuator.symbol))
        if drive:
            print(drive_sizing_text(scenario, rows, drive))
        if args.out:
            for path in write_statics(args.out, params, rows, scenario,
                                      drive):
                print(f"wrote {path}")


def _cmd_stability(args) -> None:
    from lift_drake.stability import (analyze_stability, summary_text,
                                      write_stability)

    scenario = _scenario_from(args)
    with _output(args.out, "stability"):
        result = analyze_stability(scenario)
        print(summary_text(result))
        for path in write_stability(args.out, result):
            print(f"wrote {path}")


def _assignments(values, what: str) -> dict:
    """{name: float} from NAME=VALUE arguments."""
    found = {}
    for text in values or ():
        name, sep, value = text.partition("=")
        try:
            number = float(value)
        except ValueError:
            number = math.nan
        if not sep or not name or not math.isfinite(number):
            raise UserError(f"--{what} {text!r} is invalid: must be "
                            "JOINT=VALUE with a finite number")
        found[name] = number
    return found


def _chain_points(values) -> dict:
    """{label: (body, (x, y, z))} from NAME=BODY:X,Y,Z arguments."""
    points = {}
    for text in values or ():
        label, _, rest = text.partition("=")
        body, _, xyz = rest.partition(":")
        try:
            point = tuple(float(x) for x in xyz.split(","))
        except ValueError:
            point = ()
        if not label or not body or len(point) != 3 or \
                not all(map(math.isfinite, point)):
            raise UserError(f"--point {text!r} is invalid: must be "
                            "NAME=BODY:X,Y,Z (m, in the body's frame)")
        points[label] = (body, point)
    return points


def _cmd_chain(args) -> None:
    from pydrake.systems.analysis import SimulatorConfig

    from lift_drake import linkages
    from lift_drake.chain import ChainConfig, simulate_chain, write_chain
    from lift_drake.io import read_input_file
    from lift_drake.outputs import name_from_stem

    applied_force, gravity = None, args.gravity
    example = linkages.EXAMPLES.get(args.sdf)
    if example is not None:
        text, name = example.sdf(args.windows), args.sdf
        applied_force = example.applied_force
        if example.gravity is not None:
            gravity = example.gravity
    else:
        path = Path(args.sdf)
        text = read_input_file(path, "SDF file")
        name = name_from_stem(path.stem)
    config = ChainConfig(
        duration=args.duration, sample_period=args.sample_period,
        gravity=gravity, positions=_assignments(args.position, "position"),
        velocities=_assignments(args.velocity, "velocity"),
        points=_chain_points(args.point),
        simulator=SimulatorConfig(integration_scheme=args.scheme,
                                  accuracy=args.accuracy,
                                  max_step_size=args.max_step))
    with _output(args.out, "chain"):
        started = time.perf_counter()
        run = simulate_chain(text, config, applied_force)
        wall = time.perf_counter() - started
        summary = run.summary()
        print(f"{name}: {summary['samples']} samples over "
              f"{summary['duration']:g} s in {wall:.2f} s, "
              f"{summary['steps']} steps; mechanical energy's relative "
              f"change {summary['energy_drift']:.2e}, largest closure gap "
              f"{summary['max_closure_residual']:.2e} m")
        for path in write_chain(args.out, run, name):
            print(f"wrote {path}")


def _cmd_write_sdf(args) -> None:
    from lift_drake.sdf_model import write_lift_sdf

    write_lift_sdf(_lift_of(args.lift, args.params), args.out)
    print(f"wrote {args.out}")


def _cmd_campaign(args) -> None:
    from lift_drake.campaign import run_campaign

    results = run_campaign(args.out, duration=args.duration, jobs=args.jobs,
                           b_model=args.b_model, drives=args.drives)
    print()
    print(results.tables_markdown)
    print(f"campaign finished in {results.wall_time:.1f} s; wrote "
          f"{results.output_dir}/: {results.files_summary()}")
    print(f"open {results.output_dir / 'report.html'} in a browser")


def _cmd_scenarios(args) -> None:
    from lift_drake.scenario import load_scenario, named_scenarios

    for name in named_scenarios():
        scenario = load_scenario(name)
        print(f"{name:<8s} {scenario.model:<8s} {scenario.description}")


METRIC_ROWS = (  # (field, label, unit, format)
    ("rise_time", "rise time", "s", ".4f"),
    ("maximum_overshoot", "maximum overshoot", "%", ".3f"),
    ("settling_time", "settling time (5 %)", "s", ".4f"),
    ("steady_state_error", "steady-state error", "m", ".3e"),
    ("peak_control_force", "peak force on the lift", "N", ".4e"),
    ("max_constraint_violation", "max closure gap", "m", ".2e"),
    ("computational_time", "computational time", "s", ".3f"),
)


DESCENT_LABELS = {"rise_time": "fall time (10-90 %)",
                  "maximum_overshoot": "overshoot below h_e"}
"""The labels of the metrics a descent mirrors (``lift_drake.metrics``)."""


def metrics_text(metrics) -> str:
    """The metrics of a run as an aligned table (Tables 8-9's digits)."""
    lines = []
    for name, label, unit, spec in METRIC_ROWS:
        if metrics.descent:
            label = DESCENT_LABELS.get(name, label)
        value = getattr(metrics, name)
        if value is None:
            continue
        text = "not settled" if value != value else format(value, spec)
        lines.append(f"  {label:<22s} {text:>12s} {unit}")
    for fault in metrics.faults:
        lines.append(
            f"  {fault.type.replace('_', ' ')} at t = {fault.time:g} s, h = "
            f"{fault.height_at_fault:.4f} m: height lost "
            f"{fault.height_lost:.4g} m, descent speed peak "
            f"{fault.peak_descent_speed:.4g} m/s, at the end "
            f"{fault.final_descent_speed:.4g} m/s")
    chassis = metrics.chassis
    if chassis is not None:
        lift_off = ("no wheel lifted" if chassis.first_lift_off is None
                    else f"a wheel lifted at t = {chassis.first_lift_off:g} s")
        lines.append(
            f"  on wheels: smallest reaction {chassis.smallest_reaction:.4g} "
            f"N ({chassis.smallest_reaction_wheel} at t = "
            f"{chassis.smallest_reaction_time:g} s), {lift_off}, largest "
            f"tilt {chassis.largest_tilt:.3g} deg, smallest tip margin "
            f"{chassis.smallest_tip_margin:.3g} m")
    return "\n".join(lines)


def _warn(message: str) -> None:
    print(f"lift-drake: warning: {message}", file=sys.stderr)


def _progress(t, duration, elapsed, eta) -> None:
    end = "\r" if sys.stderr.isatty() else "\n"
    print(f"  {t:8.3f} of {duration:g} s simulated, {t / elapsed:.2f} s/s, "
          f"about {eta:.0f} s to go", end=end, file=sys.stderr, flush=True)


def _scenario_from(args, **changes):
    """The scenario ``args.scenario`` names, with the command line's
    --model and --duration (where the command has them and they are
    given) and ``changes``, validated."""
    from lift_drake.scenario import load_scenario

    for name in ("model", "duration"):
        if getattr(args, name, None) is not None:
            changes.setdefault(name, getattr(args, name))
    return load_scenario(args.scenario).replace(**changes).validate()


def _cmd_run(args) -> None:
    from lift_drake.outputs import open_output

    scenario = _scenario_from(args)
    with open_output(args.out, "runs") as out:
        if args.html and out.inside(args.html) is None:
            from lift_drake.io import check_owned_file
            from lift_drake.visualization import RECORDING_SIGNATURE

            check_owned_file(args.html, RECORDING_SIGNATURE)
        _run(args, scenario, out)


def _announce_estimate(scenario, max_wall) -> None:
    """Before a run: the wall time it will take, and why it is long."""
    from lift_drake.simulation import estimate_wall_time, stiffness_note
    from lift_drake.sweep import duration_text

    estimate = estimate_wall_time(scenario)
    if estimate > 5.0:
        print(f"estimated run time: about {duration_text(estimate)} of wall "
              "clock" + ("" if max_wall else
                         " (--max-wall SECONDS bounds it)"),
              file=sys.stderr)
        note = stiffness_note(scenario)
        if note:
            _warn(note)


def _run(args, scenario, out) -> None:
    from lift_drake.errors import RunError
    from lift_drake.metrics import run_metrics
    from lift_drake.models import model_class
    from lift_drake.simulation import simulate

    label = f"{scenario.name}_{scenario.model}"
    for note in scenario.warnings():
        _warn(note)
    _announce_estimate(scenario, args.max_wall)
    meshcat = None
    if args.meshcat or args.html:
        from lift_drake.visualization import quiet_meshcat

        meshcat = quiet_meshcat()
        if args.meshcat:
            print(f"meshcat (while this command runs): {meshcat.web_url()}")
    live = meshcat is not None and model_class(scenario.model).draws_itself
    if live and args.html:
        meshcat.StartRecording()
    try:
        result = simulate(scenario, meshcat=meshcat if live else None,
                          max_wall=args.max_wall, progress=_progress)
    except RunError as e:
        if e.partial is not None and len(e.partial.time):
            partial = out.write_text(f"{label}.partial.csv",
                                     e.partial.to_csv_text())
            e.args = (f"{e.args[0]} (the time histories up to t = "
                      f"{e.partial.time[-1]:.4g} s are in {partial})",)
        raise
    if live and args.html:
        meshcat.StopRecording()
        meshcat.PublishRecording()
    elif meshcat is not None:
        # The models without geometry are replayed on the plant's.
        from lift_drake.visualization import animate

        animate(result, meshcat)
    csv = out.write_text(f"{label}.csv", result.to_csv_text())
    out.remove(f"{label}.partial.csv")      # an earlier failed run's
    metrics = run_metrics(result)
    print(f"{scenario.name} on the {model_class(scenario.model).label}, "
          f"{scenario.duration:g} s simulated:")
    print(metrics_text(metrics))
    for event in result.events:
        print(f"  event: {event}")
    for note in result.warnings():
        _warn(note)
    print(f"wrote {csv}")
    if args.html:
        from lift_drake.visualization import (RECORDING_SIGNATURE,
                                              recording_html)

        out.write_named(args.html, recording_html(meshcat),
                        RECORDING_SIGNATURE)
        print(f"wrote {args.html} (a self-contained meshcat recording)")


def _cmd_analyze(args) -> None:
    from lift_drake.analysis import analyze_loop, write_analysis

    scenario = _scenario_from(args)
    with _output(args.out, "analysis"):
        analysis = analyze_loop(scenario)
        print(analysis.to_text())
        for path in write_analysis(analysis, args.out):
            print(f"wrote {path}")
    for warning in analysis.warnings():
        _warn(warning)


def _cmd_tune(args) -> int:
    from lift_drake.tuning import load_spec, tune, write_tuning

    from lift_drake.sweep import duration_text

    spec, folder = load_spec(args.spec)
    with _output(args.out, "tuning"):
        tty = sys.stderr.isatty()
        start = time.perf_counter()
        last = [0.0]

        def log(count, budget, margin, best):
            now = time.perf_counter()
            if not (tty or now - last[0] > 5 or count == budget):
                return
            last[0] = now
            eta = (now - start) / count * (budget - count)
            print(f"  candidate {count}/{budget}: margin {margin:+.4f}, "
                  f"best so far {best:+.4f}, about {duration_text(eta)} "
                  "to go (and the checks)", end="\r" if tty else "\n",
                  file=sys.stderr, flush=True)

        result = tune(spec, folder, log=log, max_wall=args.max_wall)
        if tty:
            print(file=sys.stderr)
        print(result.to_text())
        for path in write_tuning(result, args.out, folder):
            print(f"wrote {path}")
    if result.unchecked and not result.fails_a_check:
        _warn("not checked: " + ", ".join(result.unchecked) + " (the "
              "--max-wall budget stopped those runs; give a longer one)")
    return 1 if result.fails_a_check else 0


def _cmd_loads(args) -> None:
    import numpy as np

    from lift_drake.loads import (run_rows, static_loads, static_rows,
                                  summary, summary_text, write_loads)
    from lift_drake.parameters import check_height
    from lift_drake.simulation import simulate

    if not MODELS.get(args.model).gives_loads:
        raise UserError(
            f"--model {args.model!r} is invalid: it gives no joint forces; "
            "use one of " + ", ".join(MODELS.names(
                where=lambda model: model.gives_loads)))
    scenario = _scenario_from(args, record_loads=True)
    if scenario.mechanism is not None:
        raise UserError("lift-drake loads takes the paper's lift (the "
                        "scenario's lift parameters), not a mechanism file")
    lift = scenario.lift
    _check_heights(args)
    if args.heights:
        heights = args.heights
        for h in heights:
            check_height("--heights", h, lift.top_height)
    else:
        heights = np.linspace(lift.physical.initial_height,
                              lift.physical.final_height, args.points)
    with _output(args.out, "loads"):
        statics = [static_loads(lift, float(h), args.actuation)
                   for h in heights]
        static = static_rows(statics)
        run = None
        if args.actuation == "front":
            print(f"running {scenario.name} on the {scenario.model} model "
                  "for its joint forces ...", file=sys.stderr)
            _announce_estimate(scenario, None)
            run = run_rows(simulate(scenario, progress=_progress))
        else:
            print("--actuation shared is a static load case (the models are "
                  "actuated on the front roller): no run", file=sys.stderr)
        note = (f"actuation {args.actuation}; minimum-norm multipliers of an "
                "overconstrained lift (lift_drake.loads)")
        print(summary_text(summary(static, run)))
        for path in write_loads(args.out, static, run, note):
            print(f"wrote {path}")


def _cmd_sweep(args) -> None:
    from lift_drake.sweep import (DaskExecutor, LocalExecutor,
                                  SerialExecutor, load_sweep_spec, run_sweep)

    from lift_drake.outputs import open_output
    from lift_drake.sweep import check_scheduler_address, sweep_settings

    spec, folder = load_sweep_spec(args.spec)
    out = Path(args.out) if args.out else Path("output/sweeps") / spec.name
    if args.scheduler:
        check_scheduler_address(args.scheduler)
    if args.scheduler:
        def executor():
            return DaskExecutor(address=args.scheduler)
    elif args.dask_local:
        def executor():
            return DaskExecutor(workers=args.dask_local)
    else:
        from lift_drake.simulation import default_jobs

        jobs = args.jobs or default_jobs()

        def executor():
            return SerialExecutor() if jobs == 1 else LocalExecutor(jobs)
    with open_output(out, "sweep"):
        print(f"sweep {spec.name}: {sweep_settings(spec, folder)}",
              file=sys.stderr)
        rows = run_sweep(spec, folder, out, executor, resume=args.resume)
    failed = sum(r["status"] != "ok" for r in rows)
    print(f"{len(rows)} cases, {failed} failed; wrote {out}/results.csv, "
          "summary.md and the figures")


def _output(folder, kind):
    """The output folder ``folder`` of ``kind`` open (checked, marked and
    locked: ``lift_drake.outputs``) for the whole command, before any of
    its work; nothing when ``folder`` is None (statics without --out)."""
    if folder is None:
        return nullcontext()
    from lift_drake.outputs import open_output

    return open_output(folder, kind)


def _add_params_argument(parser) -> None:
    parser.add_argument("--params", help="lift parameters YAML (default: "
                        "the paper's, scenarios/lift_paper.yaml)")


def _add_lift_arguments(parser) -> None:
    """LIFT (a scenario or a lift parameters file) or --params."""
    parser.add_argument("lift", nargs="?", help="a scenario (name or "
                        "file, e.g. N3_cylinder) or a lift parameters YAML "
                        "(default: the paper's lift)")
    _add_params_argument(parser)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="lift-drake",
        description="Modeling and control of a pantograph scissor lift "
                    "(Drake).")
    sub = parser.add_subparsers(dest="command", required=True)

    campaign = sub.add_parser("campaign", help="run the paper's campaign "
                              "(Section 6): cases A1-A3, B1-B3, agreement "
                              "tests, the drive scenarios; tables, figures, "
                              "time histories")
    campaign.add_argument("--out", default="output/campaign",
                          help="output folder (default: output/campaign)")
    campaign.add_argument("--duration", type=_positive_float,
                          help="shorten every run to this many seconds "
                          "(default: each scenario's own, T_s = 10 s)")
    campaign.add_argument("--b-model", choices=MODELS_CHOICES,
                          default="plant",
                          help="model of cases B1-B3, Table 9 (default: "
                          "plant; the paper used its redundant model)")
    campaign.add_argument("--jobs", type=_jobs,
                          help="worker processes (default: one per core)")
    campaign.add_argument("--no-drives", dest="drives", action="store_false",
                          help="leave out the drive scenarios (B1_hydraulic,"
                          " N3_hydraulic, N3_electric on every model: most "
                          "of the campaign's time)")
    campaign.set_defaults(func=_cmd_campaign)

    run = sub.add_parser("run", help="run one scenario")
    run.add_argument("scenario", help="a named scenario (see 'lift-drake "
                     "scenarios') or a scenario YAML file")
    run.add_argument("--model", choices=MODELS_CHOICES,
                     help="override the scenario's model")
    run.add_argument("--duration", type=_positive_float,
                     help="override the simulated time (s)")
    run.add_argument("--out", default="output/runs",
                     help="folder of the CSV time history "
                     "(default: output/runs)")
    run.add_argument("--meshcat", action="store_true",
                     help="show the run in meshcat (the plant live; the "
                     "continuous models replayed on its geometry)")
    run.add_argument("--html", help="save a self-contained meshcat "
                     "recording of the run to this HTML file")
    run.add_argument("--max-wall", type=_positive_float, metavar="SECONDS",
                     help="stop the run (exit status 3) after this much "
                     "wall-clock time, keeping what it reached")
    run.set_defaults(func=_cmd_run)

    analyze = sub.add_parser(
        "analyze", help="linearize a scenario's closed loop at h_e: poles, "
        "gain and phase margins, Bode plot of the loop transfer")
    analyze.add_argument("scenario", help="a named scenario or a scenario "
                         "YAML file")
    analyze.add_argument("--model", choices=MODELS_CHOICES,
                         help="override the scenario's model (Drake's "
                         "Linearize runs through the minimal model)")
    analyze.add_argument("--out", default="output/analysis",
                         help="folder of <scenario>_loop.json and "
                         "<scenario>_bode.png (default: output/analysis)")
    analyze.set_defaults(func=_cmd_analyze)

    tune = sub.add_parser(
        "tune", help="tune the tracking controller (force drives), the "
        "valve controller (hydraulic drives) or the speed controller "
        "(electric drives) and its plan to a "
        "specification (exit status 1 if it cannot be met)")
    tune.add_argument("spec", help="a specification YAML file, or a shipped "
                      "one: raise_2000kg, raise_hydraulic, raise_electric, too_fast")
    tune.add_argument("--out", default="output/tuning",
                      help="folder of <name>_tuned.yaml (a scenario for "
                      "'lift-drake run'), <name>_tuning.json and .txt "
                      "(default: output/tuning)")
    tune.add_argument("--max-wall", type=_positive_float, metavar="SECONDS",
                      help="stop any check of the winner after this much "
                      "wall-clock time (it is reported as not checked)")
    tune.set_defaults(func=_cmd_tune)

    loads = sub.add_parser(
        "loads", help="the force in every pin and roller: static over the "
        "height range (eq. 39 held) and along the scenario's run")
    loads.add_argument("scenario", help="a named scenario or a scenario "
                       "YAML file (its lift, heights and run)")
    # Which models give joint forces is known once they are imported:
    # _cmd_loads checks it, so that building the parser imports none.
    loads.add_argument("--model", choices=MODELS_CHOICES,
                       default="redundant", help="the model of the run, one "
                       "that gives joint forces (default: redundant, "
                       "Section 5, whose multipliers give every joint)")
    loads.add_argument("--heights", type=_finite_float, nargs="+",
                       help="static heights (m; default: --points from "
                       "h_0 to h_e)")
    loads.add_argument("--points", type=_positive_int, default=15,
                       help="static heights from h_0 to h_e (default 15)")
    loads.add_argument("--actuation", choices=("front", "shared"),
                       default="front", help="the paper's actuator on the "
                       "front bottom roller (default), or half on each "
                       "bottom roller (a static case only)")
    loads.add_argument("--duration", type=_positive_float,
                       help="override the run's simulated time (s)")
    loads.add_argument("--out", default="output/loads",
                       help="output folder (default: output/loads)")
    loads.set_defaults(func=_cmd_loads)

    sweep = sub.add_parser(
        "sweep", help="run a sweep or Monte Carlo of a scenario's fields, "
        "locally or on a Dask cluster")
    sweep.add_argument("spec", help="a sweep specification YAML file, or a "
                       "shipped one: payload_gain, payload_offset, "
                       "monte_carlo")
    sweep.add_argument("--out", help="results folder (default: "
                       "output/sweeps/<name>)")
    backend = sweep.add_mutually_exclusive_group()
    backend.add_argument("--jobs", type=_jobs,
                         help="local worker processes (default: one per "
                         "core)")
    backend.add_argument("--dask-local", type=_jobs, metavar="N",
                         help="start a Dask LocalCluster of N workers")
    backend.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                         help="run on an existing Dask scheduler")
    sweep.add_argument("--resume", action="store_true",
                       help="finish a sweep in --out: the cases already in "
                       "its results.csv are not run again")
    sweep.set_defaults(func=_cmd_sweep)

    scenarios = sub.add_parser("scenarios", help="list the named scenarios")
    scenarios.set_defaults(func=_cmd_scenarios)

    design = sub.add_parser("design", help="print the Section 4 design "
                            "summary (statics, linearization, gains)")
    _add_lift_arguments(design)
    design.set_defaults(func=_cmd_design)

    statics = sub.add_parser("statics", help="actuator force holding the "
                             "lift (eq. 39) and stroke over its range")
    _add_lift_arguments(statics)
    statics.add_argument("--heights", type=_finite_float, nargs="+",
                         help="platform heights (m), each in (0, N L)")
    statics.add_argument("--points", type=_positive_int, default=11,
                         help="evenly spaced heights from h_0 to h_e when "
                         "--heights is not given (default 11)")
    statics.add_argument("--out", help="folder for statics.csv and "
                         "statics.png (default: print only)")
    statics.set_defaults(func=_cmd_statics)

    stability = sub.add_parser(
        "stability", help="static stability on the chassis: wheel "
        "reactions, tipping margins, the allowed load over the height")
    stability.add_argument("scenario", help="a named scenario or a scenario "
                           "YAML file (its lift and its 'stability' section:"
                           " chassis, slope, wind, manual force, placements)")
    stability.add_argument("--out", default="output/stability",
                           help="output folder (default: output/stability)")
    stability.set_defaults(func=_cmd_stability)

    chain = sub.add_parser(
        "chain", help="simulate any linkage's closed chain from its SDF "
        "(drake:ball_constraint closures exact): joint histories, energy, "
        "closure gaps as CSV")
    chain.add_argument("sdf", help="an SDF file, or an IFToMM benchmark "
                       "problem: A01 (pendulum), A02 (N four-bar), A03 "
                       "(Andrews' squeezer), A04 (Bricard)")
    chain.add_argument("--windows", type=_positive_int, default=40,
                       help="A02's N (default 40, the benchmark's)")
    chain.add_argument("--duration", type=_finite_float, default=1.0,
                       help="simulated time, s (default 1)")
    chain.add_argument("--sample-period", type=_finite_float, default=0.01,
                       help="s between samples (default 0.01)")
    chain.add_argument("--gravity", type=_finite_float, default=9.81,
                       help="m/s^2 along -z (default 9.81)")
    chain.add_argument("--accuracy", type=_finite_float, default=1e-8,
                       help="the integrator's relative accuracy (default "
                       "1e-8)")
    chain.add_argument("--scheme", default="runge_kutta5",
                       help="Drake's integration scheme (default "
                       "runge_kutta5)")
    chain.add_argument("--max-step", type=_finite_float, default=0.05,
                       help="largest step, s (default 0.05)")
    chain.add_argument("--position", action="append", metavar="JOINT=VALUE",
                       help="an initial joint position (rad or m; the "
                       "others are solved so that the closures hold)")
    chain.add_argument("--velocity", action="append", metavar="JOINT=VALUE",
                       help="an initial joint speed (the others are solved "
                       "from the closures)")
    chain.add_argument("--point", action="append",
                       metavar="NAME=BODY:X,Y,Z",
                       help="a point to record (position and velocity)")
    chain.add_argument("--out", default="output/chain",
                       help="output folder (default: output/chain)")
    chain.set_defaults(func=_cmd_chain)

    sdf = sub.add_parser("write-sdf", help="write the lift's SDF for a set "
                         "of parameters")
    _add_lift_arguments(sdf)
    sdf.add_argument("--out", default="output/scissor_lift.sdf",
                     help="output file (default: output/scissor_lift.sdf)")
    sdf.set_defaults(func=_cmd_write_sdf)
    return parser


EXIT_STATUSES = {0: "success",
                 1: "lift-drake tune: the specification cannot be met (the "
                 "best compromise is written)",
                 2: "bad input or environment: a value, a file, a setting or "
                 "an output path (one line says which)",
                 3: "the run failed as a run: it diverged, left the lift's "
                 "range, opened its closures, tipped over on its wheels, "
                 "hit --max-wall or Drake's solver failed (one line says "
                 "when and why)",
                 129: "stopped by SIGHUP", 130: "stopped by SIGINT (Ctrl-C)",
                 131: "stopped by SIGQUIT", 143: "stopped by SIGTERM"}
"""The command line's exit statuses (docs/guide/commands.md): a signal ends a command with
128 + its number (``errors.STOP_SIGNALS``)."""
def _one_line(error: BaseException) -> str:
    return " ".join(str(error).split())


def _stop(signum, frame):
    from lift_drake.errors import Stopped

    raise Stopped(signum)    # unwinds: temporary folders and workers go


class QuietStream:
    """sys.stdout or sys.stderr that goes on silently when its reader is
    gone (``| head``: a closed pipe) or the stream is closed: what a
    command computes, writes and returns must not depend on whether
    anyone reads its messages. The first failed write points the file
    descriptor at /dev/null, so no later write or the interpreter's last
    flush fails again."""

    def __init__(self, stream):
        self._stream = stream

    def _silence(self) -> None:
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, self._stream.fileno())
            os.close(devnull)
        except (OSError, ValueError, AttributeError):
            self._stream = None

    def write(self, text):
        if self._stream is not None:
            try:
                return self._stream.write(text)
            except (BrokenPipeError, ValueError, OSError):
                self._silence()
        return len(text)

    def flush(self):
        if self._stream is not None:
            try:
                self._stream.flush()
            except (BrokenPipeError, ValueError, OSError):
                self._silence()
                try:
                    if self._stream is not None:
                        self._stream.flush()
                except (OSError, ValueError):
                    self._stream = None

    def isatty(self) -> bool:
        try:
            return self._stream is not None and self._stream.isatty()
        except (ValueError, OSError):
            return False

    def fileno(self) -> int:
        if self._stream is None:
            raise OSError("the stream is closed")
        return self._stream.fileno()

    def __getattr__(self, name):
        return getattr(self._stream, name)


def guard_standard_streams() -> None:
    """Standard file descriptors that were closed (``>&-``) are opened on
    /dev/null, so that no file the command opens gets their numbers; then
    sys.stdout and sys.stderr become QuietStreams."""
    import io

    for fd in (0, 1, 2):
        try:
            os.fstat(fd)
        except OSError:
            opened = os.open(os.devnull, os.O_RDWR)
            if opened != fd:
                os.dup2(opened, fd)
                os.close(opened)
    for name, fd in (("stdout", 1), ("stderr", 2)):
        stream = getattr(sys, name)
        if stream is None:
            stream = io.TextIOWrapper(open(fd, "wb", closefd=False),
                                      line_buffering=True)
        if not isinstance(stream, QuietStream):
            setattr(sys, name, QuietStream(stream))


def main(argv=None) -> int:
    import signal

    from lift_drake.errors import STOP_SIGNALS, RunError, Stopped

    guard_standard_streams()
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:           # --help, or a usage error (2)
        sys.stdout.flush()
        return int(e.code or 0)
    if threading_is_main():
        for name in STOP_SIGNALS:
            signal.signal(getattr(signal, name), _stop)
    try:
        status = args.func(args) or 0
        sys.stdout.flush()
    except USER_ERRORS as e:
        print(f"lift-drake: error: {_one_line(e)}", file=sys.stderr)
        return 2
    except RunError as e:
        print(f"lift-drake: run failed: {_one_line(e)}", file=sys.stderr)
        return 3
    except OSError as e:
        # The environment: a full disk, a read-only folder, a permission.
        where = f" ({e.filename})" if e.filename else ""
        print(f"lift-drake: error: {e.strerror or _one_line(e)}{where}",
              file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("lift-drake: stopped by SIGINT (Ctrl-C)", file=sys.stderr)
        return 128 + signal.SIGINT
    except Stopped as e:
        print(f"lift-drake: stopped by {signal.Signals(e.signum).name}",
              file=sys.stderr)
        return 128 + e.signum
    return status


def threading_is_main() -> bool:
    import threading

    return threading.current_thread() is threading.main_thread()


if __name__ == "__main__":
    sys.exit(main())
