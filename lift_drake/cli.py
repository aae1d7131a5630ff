"""The ``lift-drake`` command line.

    lift-drake design [--params FILE]      Section 4 design summary
    lift-drake write-sdf [--params FILE] [--out FILE]

Every error a user can cause (a bad file, an invalid value) is printed as one
line ``lift-drake: error: ...`` with exit status 2.
"""

import argparse
import sys

from lift_drake.io import ConfigError
from lift_drake.parameters import LiftParameterError, LiftParameters, \
    load_lift_parameters

USER_ERRORS = (ConfigError, LiftParameterError, ValueError, FileNotFoundError)


def _load_params(path) -> LiftParameters:
    return LiftParameters() if path is None else load_lift_parameters(path)


def _cmd_design(args) -> None:
    from lift_drake.design import design_summary

    print(design_summary(_load_params(args.params)).to_text())


def _cmd_write_sdf(args) -> None:
    from lift_drake.paths import LIFT_SDF
    from lift_drake.sdf_model import write_lift_sdf

    out = args.out or LIFT_SDF
    write_lift_sdf(_load_params(args.params), out)
    print(f"wrote {out}")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="lift-drake",
        description="Modeling and control of a pantograph scissor lift "
                    "(Drake).")
    sub = parser.add_subparsers(dest="command", required=True)

    design = sub.add_parser("design", help="print the Section 4 design "
                            "summary (statics, linearization, gains)")
    design.add_argument("--params", help="lift parameters YAML "
                        "(default: the paper's, scenarios/lift_paper.yaml)")
    design.set_defaults(func=_cmd_design)

    sdf = sub.add_parser("write-sdf", help="write the lift's SDF for a set "
                         "of parameters")
    sdf.add_argument("--params", help="lift parameters YAML "
                     "(default: the paper's)")
    sdf.add_argument("--out", help="output file (default: "
                     "sdf/scissor_lift.sdf)")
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
