"""The actuator sizing chart: the force that holds the lift at rest
(eq. 39 generalized) against the platform height for N = 1..4 stages of the
paper's lift, driven by the roller force and by the cylinder of
scenarios/N3_cylinder.yaml, with the chamber pressure of the hydraulic
cylinders of B1_hydraulic (110 mm bore) and N3_hydraulic (150 mm) on the
right. Writes docs/sizing_chart.png (or --out)."""

import argparse

from lift_drake.figures import save_figure_file
from lift_drake.scenario import load_scenario
from lift_drake.sizing import sizing_chart


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", default="docs/sizing_chart.png")
    args = parser.parse_args(argv)
    figure = sizing_chart(load_scenario("N3_roller").lift,
                          load_scenario("N3_cylinder").lift,
                          drives=(load_scenario("B1_hydraulic"),
                                  load_scenario("N3_hydraulic")))
    save_figure_file(figure, args.out)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
