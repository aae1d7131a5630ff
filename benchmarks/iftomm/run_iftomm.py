"""The IFToMM multibody benchmark problems on lift_drake's closed chain.

    python benchmarks/iftomm/run_iftomm.py [--windows 10 20 40]
        [--duration 20] [--accuracy 1e-6] [--out benchmarks/iftomm/results]
        [--baseline DIR]

The problems are written as SDF by ``lift_drake.linkages`` (copies land in
--out) and integrated by ``lift_drake.chain.simulate_chain`` (Runge-Kutta
5 with error control, steps of at most 0.05 s, closures projected after
every step):

- A01, the simple pendulum, 1 kg on a massless 1 m bar released
  horizontal: its period against the closed form 4 sqrt(L/g) K(1/2);
- A02, the N four-bar mechanism: N = 1 over 5 s and every --windows N over
  --duration s, B0 against the closed form of the parallelogram branch
  (every crank at one angle, the couplers translating: a pendulum equation
  in that angle, integrated at 1e-12), the energy drift, the closures, the
  wall time and the cost of one derivative evaluation; the IFToMM
  high-precision bound on B0 is 1e-3 m;
- A03, Andrews' squeezer (driven, no gravity) over 0.03 s: its angles
  against the published reference at 0.03 s;
- A04, the Bricard loop (overconstrained: 6 closure rows of rank 4 on 5
  coordinates) as the benchmark places it, from rest: energy drift and
  closures over 10 s, and its point P3 in the benchmark's frame
  (A04_P3.csv) for the comparison with the reference solution;
- the lift's continuous plant on case B1 (10 s), here and with
  --baseline on another checkout in the same run (its wall time must not
  grow).

Writes results.json and results.md into --out.
"""

import argparse
import json
import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import SimulatorConfig
from scipy.interpolate import CubicHermiteSpline
from scipy.special import ellipk

from lift_drake import linkages
from lift_drake.chain import ChainConfig, initial_state, simulate_chain
from lift_drake.models.continuous_plant import ClosedChain

HERE = Path(__file__).resolve().parent
G = 9.81
HIGH_PRECISION = 1e-3
"""m: the IFToMM library's high-precision bound on A02's B0."""


def _config(duration, accuracy, **kwargs):
    return ChainConfig(duration=duration, gravity=G, simulator=SimulatorConfig(
        integration_scheme="runge_kutta5", accuracy=accuracy,
        max_step_size=0.05), **kwargs)


def _timed(sdf, config):
    started = time.perf_counter()
    try:
        run = simulate_chain(sdf, config)
    except RuntimeError as error:
        return None, time.perf_counter() - started, str(error).splitlines()[0]
    return run, time.perf_counter() - started, None


def a01(accuracy):
    run, wall, error = _timed(linkages.pendulum_sdf(), _config(
        2.5, accuracy, points={"bob": ("bob", (0, 0, 0))}))
    x, vx = run.points["bob"][:, 0], run.points["bob"][:, 3]
    roots = CubicHermiteSpline(run.times, x, vx).roots(extrapolate=False)
    period = 2 * (roots[1] - roots[0])
    expected = 4 * math.sqrt(1.0 / G) * ellipk(0.5)
    return {"wall_s": wall, "period_s": period, "closed_form_s": expected,
            "period_error_s": abs(period - expected),
            "energy_drift": run.energy_drift, **run.statistics}


def evaluation_costs(windows, rounds=7, repeats=100):
    """Seconds per derivative evaluation of the N four-bar's chain at its
    initial state, for every N of ``windows``: the N interleaved in each
    of ``rounds`` rounds of ``repeats`` evaluations (so that a slower spell
    of the machine falls on all of them alike), the least round's mean."""
    chains = {}
    for n in windows:
        chain = ClosedChain(linkages.n_four_bar_sdf(n), gravity=G)
        chains[n] = (chain, initial_state(chain, {}, {"pivot_0": 1.0}),
                     np.zeros(chain.actuation.shape[1]))
    best = {n: math.inf for n in windows}
    for _ in range(rounds):
        for n, (chain, x, u) in chains.items():
            started = time.perf_counter()
            for _ in range(repeats):
                chain.accelerations(x, u)
            best[n] = min(best[n], (time.perf_counter() - started) / repeats)
    return best


def a02(n, duration, accuracy):
    run, wall, error = _timed(linkages.n_four_bar_sdf(n), _config(
        duration, accuracy, sample_period=duration / 400,
        velocities={"pivot_0": 1.0},
        points={"B0": ("crank_0", (0.5, 0, 0))}))
    result = {"n": n, "duration_s": duration, "wall_s": wall}
    if run is None:
        return {**result, "failed": error}
    x, z = linkages.n_four_bar_parallelogram_b0(n, run.times, gravity=G)
    b0 = run.points["B0"]
    deviation = np.hypot(b0[:, 0] - x, b0[:, 2] - z)
    beyond = np.nonzero(deviation > HIGH_PRECISION)[0]
    return {**result, "b0_error_m": float(deviation.max()),
            "b0_within_high_precision_until_s": float(
                run.times[beyond[0]] if len(beyond) else run.times[-1]),
            "energy_drift": run.energy_drift, **run.statistics}


def a03(accuracy):
    config = _config(0.03, accuracy, sample_period=3e-4)
    config.simulator.max_step_size = 1e-3
    started = time.perf_counter()
    run = simulate_chain(linkages.andrews_squeezer_sdf(), config,
                         applied_force=linkages.andrews_forces)
    wall = time.perf_counter() - started
    angles = linkages.ANDREWS["angles"]
    reference = linkages.ANDREWS_REFERENCE["angles"]
    error = max(abs(run.positions[-1, k] + angles[n.removesuffix("_q")]
                    - reference[n.removesuffix("_q")])
                for k, n in enumerate(run.position_names))
    return {"wall_s": wall, "angle_error_rad": float(error),
            "energy_drift": float("nan"), **run.statistics}


def a04(accuracy, out=None):
    """A04 as the benchmark places it, from rest, 10 s; with ``out`` its
    point P3's positions (the benchmark's frame) to ``A04_P3.csv`` there,
    for the comparison with the benchmark's reference solution."""
    chain = ClosedChain(linkages.bricard_sdf(), gravity=G)
    run, wall, error = _timed(linkages.bricard_sdf(), _config(
        10.0, accuracy, points={"P3": linkages.BRICARD_P3}))
    p3 = linkages.drake_to_benchmark(run.points["P3"][:, :3])
    if out is not None:
        np.savetxt(out / "A04_P3.csv", np.column_stack([run.times, p3]),
                   delimiter=",", header="t,x,y,z (the benchmark's frame)",
                   comments="")
    return {"rows": int(len(chain.jacobian(chain.default_positions))),
            "coordinates": chain.n_q, "rank": chain.partition.rank,
            "wall_s": wall, "energy_drift": run.energy_drift,
            "p3_at_end": p3[-1].tolist(), **run.statistics}


LIFT_SCRIPT = """
import json, time
from lift_drake.scenario import load_scenario
from lift_drake.simulation import simulate
scenario = load_scenario("B1").replace(model="continuous_plant")
simulate(scenario.replace(duration=0.5))
walls = []
for _ in range(3):
    started = time.perf_counter()
    run = simulate(scenario)
    walls.append(time.perf_counter() - started)
print(json.dumps({"wall_s": sorted(walls)[1], "final_h": float(run["h"][-1]),
                  **run.statistics}))
"""


def lift_b1(checkout=None):
    """The lift's continuous plant on B1 in a fresh process (of another
    checkout with ``checkout``): the median wall time of 3 runs."""
    env = None
    if checkout is not None:
        import os
        env = {**os.environ, "PYTHONPATH": str(Path(checkout).resolve())}
    done = subprocess.run([sys.executable, "-c", LIFT_SCRIPT], env=env,
                          capture_output=True, text=True, check=True,
                          cwd=checkout or None)
    return json.loads(done.stdout.strip().splitlines()[-1])


def markdown(results) -> str:
    lines = ["# IFToMM benchmark problems on lift_drake's closed chain", "",
             f"Accuracy {results['accuracy']:g} for A02 (1e-10 for A01 and "
             f"A04; Runge-Kutta 5, steps of at most 0.05 s), "
             f"{results['machine']}.", "",
             "| problem | wall (s) | steps | evaluations | energy drift "
             "| largest closure gap (m) | other |",
             "|---|---|---|---|---|---|---|"]

    def row(name, r, other):
        if "failed" in r:
            lines.append(f"| {name} | {r['wall_s']:.2f} | | | | | failed: "
                         f"{r['failed']} |")
            return
        lines.append(
            f"| {name} | {r['wall_s']:.2f} | {r['steps']} | "
            f"{r['derivative_evaluations']} | {r['energy_drift']:.2e} | "
            f"{r['max_closure_residual']:.1e} | {other} |")

    a = results["A01"]
    row("A01 pendulum, 2.5 s", a, f"period error {a['period_error_s']:.1e}"
        " s")
    for r in results["A02"]:
        other = f"{r['evaluation_s'] * 1e6:.0f} us/evaluation"
        if "b0_error_m" in r:
            other += (f"; B0 error {r['b0_error_m']:.1e} m, within 1e-3 m "
                      f"until {r['b0_within_high_precision_until_s']:.2f} s")
        row(f"A02 N = {r['n']}, {r['duration_s']:g} s", r, other)
    windows = [r for r in results["A02"] if r["n"] > 1]
    growth = [f"N {a['n']} -> {b['n']}: "
              f"x {b['evaluation_s'] / a['evaluation_s']:.2f} "
              f"for x {b['n'] / a['n']:g}"
              for a, b in zip(windows, windows[1:])]
    if growth:
        lines.append(f"| A02's cost per evaluation | | | | | | "
                     f"{'; '.join(growth)} (interleaved rounds, the least) |")
    a = results["A03"]
    row("A03 Andrews' squeezer, 0.03 s (driven: energy n/a)", a,
        f"angles {a['angle_error_rad']:.1e} rad from the published "
        "reference")
    a = results["A04"]
    row("A04 Bricard, 10 s from rest", a, f"{a['rows']} rows of rank "
        f"{a['rank']} on {a['coordinates']} coordinates; P3 at 10 s "
        "(" + ", ".join(f"{v:.6f}" for v in a["p3_at_end"]) + ") m, its "
        "history in A04_P3.csv")
    lift = results["lift_B1"]
    lines += ["", f"The lift's continuous plant on B1 (10 s): "
              f"{lift['wall_s']:.2f} s, {lift['steps']} steps"]
    if "lift_B1_baseline" in results:
        base = results["lift_B1_baseline"]
        lines[-1] += (f"; the baseline checkout {base['wall_s']:.2f} s, "
                      f"{base['steps']} steps (same run)")
    return "\n".join(lines) + "\n"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--windows", type=int, nargs="+",
                        default=[10, 20, 40])
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--accuracy", type=float, default=1e-6)
    parser.add_argument("--out", type=Path, default=HERE / "results")
    parser.add_argument("--baseline", help="another checkout for the "
                        "lift's before/after")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    for name, text in (("A01_pendulum.sdf", linkages.pendulum_sdf()),
                       ("A02_n_four_bar_40.sdf", linkages.n_four_bar_sdf(40)),
                       ("A03_andrews_squeezer.sdf",
                        linkages.andrews_squeezer_sdf()),
                       ("A04_bricard.sdf", linkages.bricard_sdf())):
        (args.out / name).write_text(text)
    import platform
    results = {"accuracy": args.accuracy,
               "machine": f"{platform.processor() or platform.machine()}, "
                          f"Python {platform.python_version()}"}
    results["A01"] = a01(1e-10)
    print("A01", results["A01"])
    results["A02"] = [a02(1, 5.0, args.accuracy)]
    print("A02", results["A02"][-1])
    for n in args.windows:
        results["A02"].append(a02(n, args.duration, args.accuracy))
        print("A02", results["A02"][-1])
    costs = evaluation_costs([r["n"] for r in results["A02"]])
    for r in results["A02"]:
        r["evaluation_s"] = costs[r["n"]]
    results["A03"] = a03(1e-8)
    print("A03", results["A03"])
    results["A04"] = a04(1e-10, args.out)
    print("A04", results["A04"])
    results["lift_B1"] = lift_b1()
    if args.baseline:
        results["lift_B1_baseline"] = lift_b1(args.baseline)
    (args.out / "results.json").write_text(json.dumps(results, indent=2)
                                           + "\n")
    (args.out / "results.md").write_text(markdown(results))
    print(markdown(results))


if __name__ == "__main__":
    main()
