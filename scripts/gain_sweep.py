"""Sweep the feedback gains around the designed ones on the minimal model,
as the paper's Section 6.3 tuning did, and print the metrics. The diagram
is built once; each case only changes the gains in its context.

    python scripts/gain_sweep.py --duration 10
"""

import argparse

from lift_drake.design import feedback_gains
from lift_drake.diagram import build_diagram
from lift_drake.metrics import run_metrics
from lift_drake.scenario import load_scenario
from lift_drake.simulation import simulate

parser = argparse.ArgumentParser(description=__doc__)
parser.add_argument("--duration", type=float, default=10.0)
parser.add_argument("--scales", type=float, nargs="+",
                    default=[0.5, 1.0, 2.0, 3.0, 4.0])
args = parser.parse_args()

base = load_scenario("A1").replace(duration=args.duration)
closed_loop = build_diagram(base)
k_c, sigma_c = feedback_gains(base.lift)
print("k_c scale  sigma_c scale  overshoot (%)  settling (s)  peak F_c (N)")
for k_scale in args.scales:
    for sigma_scale in args.scales:
        scenario = base.replace(name=f"k{k_scale}_s{sigma_scale}")
        scenario.lift.control.proportional_gain = k_scale * k_c
        scenario.lift.control.derivative_gain = sigma_scale * sigma_c
        m = run_metrics(simulate(scenario, lift_diagram=closed_loop))
        print(f"{k_scale:9.2f}  {sigma_scale:13.2f}  "
              f"{m.maximum_overshoot:13.3f}  {m.settling_time:12.4f}  "
              f"{m.peak_control_force:12.4e}")
