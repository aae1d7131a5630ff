"""The ``lift-drake`` command line.

    lift-drake campaign [--out DIR] [--duration T] [--jobs N] [--b-model M]
    lift-drake run SCENARIO [--model M] [--out DIR] [--meshcat] [--html FILE]
    lift-drake scenarios                   list the named scenarios
    lift-drake design [--params FILE]      Section 4 design summary
    lift-drake statics [--params FILE] [--heights H ...]   eq. 39 over the range
    lift-drake write-sdf [--params FILE] [--out FILE]

Every error a user can cause (a bad file, an invalid value) is printed as one
line ``lift-drake: error: ...`` with exit status 2.
"""

import argparse
import math
import sys
from pathlib import Path

from lift_drake.errors import UserError
from lift_drake.models import MODELS
from lift_drake.parameters import LiftParameters, load_lift_parameters

USER_ERRORS = (UserError, FileNotFoundError)
"""What a user's input can cause: one line, exit status 2. Anything else
is a bug and keeps its traceback."""
MODELS_CHOICES = MODELS.names()


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(
            f"{text!r} is invalid: must be a whole number >= 1")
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

    print(design_summary(_load_params(args.params)).to_text())


def _cmd_statics(args) -> None:
    from lift_drake.design import statics_table, statics_text

    params = _load_params(args.params)
    L = params.L
    if args.heights:
        heights = args.heights
    else:
        heights = [L * k / (args.points + 1) for k in range(1, args.points + 1)]
    print(statics_text(statics_table(params, heights)))


def _cmd_write_sdf(args) -> None:
    from lift_drake.sdf_model import write_lift_sdf

    out = args.out
    write_lift_sdf(_load_params(args.params), out)
    print(f"wrote {out}")


def _cmd_campaign(args) -> None:
    from lift_drake.campaign import run_campaign

    results = run_campaign(args.out, duration=args.duration, jobs=args.jobs,
                           b_model=args.b_model)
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


def _cmd_run(args) -> None:
    from lift_drake.metrics import run_metrics
    from lift_drake.scenario import load_scenario
    from lift_drake.simulation import simulate

    scenario = load_scenario(args.scenario)
    if args.model is not None:
        scenario = scenario.replace(model=args.model)
    if args.duration is not None:
        scenario = scenario.replace(duration=args.duration)
    scenario.validate()
    meshcat = None
    if args.meshcat or args.html:
        from pydrake.geometry import Meshcat

        meshcat = Meshcat()
        print(f"meshcat: {meshcat.web_url()}")
    from lift_drake.models import model_class

    live = meshcat is not None and model_class(scenario.model).draws_itself
    if live and args.html:
        meshcat.StartRecording()
    result = simulate(scenario, meshcat=meshcat if live else None)
    if live and args.html:
        meshcat.StopRecording()
        meshcat.PublishRecording()
    elif meshcat is not None:
        # The continuous models are replayed on the plant's geometry.
        from lift_drake.visualization import animate

        animate(result, meshcat)
    if args.html:
        from lift_drake.io import write_text_atomic

        write_text_atomic(args.html, meshcat.StaticHtml())
        print(f"wrote {args.html}")
    out = Path(args.out)
    label = f"{scenario.name}_{scenario.model}"
    result.write_csv(out / f"{label}.csv")
    metrics = run_metrics(result)
    for key, value in metrics.as_dict().items():
        print(f"  {key:<26s} {value}")
    print(f"wrote {out / (label + '.csv')}")


def _add_params_argument(parser) -> None:
    parser.add_argument("--params", help="lift parameters YAML (default: "
                        "the paper's, scenarios/lift_paper.yaml)")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="lift-drake",
        description="Modeling and control of a pantograph scissor lift "
                    "(Drake).")
    sub = parser.add_subparsers(dest="command", required=True)

    campaign = sub.add_parser("campaign", help="run the paper's campaign "
                              "(Section 6): cases A1-A3, B1-B3, agreement "
                              "tests; tables, figures, time histories")
    campaign.add_argument("--out", default="output/campaign",
                          help="output folder (default: output/campaign)")
    campaign.add_argument("--duration", type=_positive_float,
                          help="shorten every run to this many seconds "
                          "(default: each scenario's own, T_s = 10 s)")
    campaign.add_argument("--b-model", choices=MODELS_CHOICES,
                          default="plant",
                          help="model of cases B1-B3, Table 9 (default: "
                          "plant; the paper used its redundant model)")
    campaign.add_argument("--jobs", type=_positive_int,
                          help="worker processes (default: one per core)")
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
    run.set_defaults(func=_cmd_run)

    scenarios = sub.add_parser("scenarios", help="list the named scenarios")
    scenarios.set_defaults(func=_cmd_scenarios)

    design = sub.add_parser("design", help="print the Section 4 design "
                            "summary (statics, linearization, gains)")
    _add_params_argument(design)
    design.set_defaults(func=_cmd_design)

    statics = sub.add_parser("statics", help="holding force (eq. 39) and "
                             "open-loop stiffness over the platform's range")
    _add_params_argument(statics)
    statics.add_argument("--heights", type=float, nargs="+",
                         help="platform heights (m), each in (0, L)")
    statics.add_argument("--points", type=_positive_int, default=11,
                         help="evenly spaced heights in (0, L) when "
                         "--heights is not given (default 11)")
    statics.set_defaults(func=_cmd_statics)

    sdf = sub.add_parser("write-sdf", help="write the lift's SDF for a set "
                         "of parameters")
    _add_params_argument(sdf)
    sdf.add_argument("--out", default="output/scissor_lift.sdf",
                     help="output file (default: output/scissor_lift.sdf)")
    sdf.set_defaults(func=_cmd_write_sdf)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        args.func(args)
    except USER_ERRORS as e:
        message = " ".join(str(e).split())
        print(f"lift-drake: error: {message}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("lift-drake: interrupted", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
