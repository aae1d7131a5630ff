"""Run case B1 on the 3D SDF plant through a Scenario and plot h(t)
against the minimal model.

    python scripts/simulate_plant.py --duration 10 --out output/b1.png
"""

import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from lift_drake.figures import save_figure_file  # noqa: E402
from lift_drake.metrics import run_metrics  # noqa: E402
from lift_drake.scenario import load_scenario  # noqa: E402
from lift_drake.simulation import simulate  # noqa: E402

parser = argparse.ArgumentParser(description=__doc__)
parser.add_argument("--duration", type=float, default=10.0)
parser.add_argument("--out", default="output/b1_plant_vs_minimal.png")
args = parser.parse_args()

b1 = load_scenario("B1").replace(duration=args.duration)
plant_run = simulate(b1)
minimal_run = simulate(b1.replace(model="minimal"))
for run in (plant_run, minimal_run):
    m = run_metrics(run)
    print(f"{m.model:8s} overshoot {m.maximum_overshoot:.3f} %, "
          f"steady-state error {m.steady_state_error:.2e} m, "
          f"wall {m.computational_time:.2f} s")

plt.plot(plant_run.time, plant_run["h"], "o-", markevery=200,
         label="3D plant")
plt.plot(minimal_run.time, minimal_run["h"], "^-", markevery=200,
         label="minimal model")
plt.xlabel("t (s)")
plt.ylabel("h (m)")
plt.legend()
save_figure_file(plt.gcf(), args.out)
print(f"wrote {args.out}")
