"""The paper's controller against the tracking controller on cases A1
(minimal model) and B1 (SAP plant) and on their lift with three stages
(A1_3stages on the minimal model, N3_roller on the SAP plant), with and
without a 2.5e5 N per stage actuator limit: the table and
figure of docs/guide/scenarios.md.

    python scripts/controller_comparison.py [--duration 10] [--out DIR]
"""

import argparse

from lift_drake.comparison import compare, table, write_comparison


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--duration", type=float, default=None,
                        help="simulated time of every run (default: 10 s)")
    parser.add_argument("--out", default="output/comparison")
    args = parser.parse_args()
    rows = compare(args.duration)
    print(table(rows))
    for path in write_comparison(rows, args.out):
        print(f"wrote {path}")


if __name__ == "__main__":      # the runs' worker processes import this
    main()
