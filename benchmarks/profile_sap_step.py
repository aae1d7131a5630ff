"""Where one SAP step's time goes (issue 27's first deliverable).

    python benchmarks/profile_sap_step.py [--scenario B1] [--duration 10]
        [--out benchmarks/results]

Runs the scenario on the SAP plant (``model: plant``) twice: once plainly,
for the wall time of the stepping (``Simulator.AdvanceTo``) and of the
recording, and once under ``cProfile``, which sees every Python function
Drake calls back into while it steps (the LeafSystems' calc methods, the
chunked advance's checks). Each callback's time (with what it calls) is
divided by the steps taken; what ``AdvanceTo`` spends outside them is
Drake's C++: the MultibodyPlant, the SAP solve, the C++ systems and the
framework. cProfile adds about a microsecond to every Python call, so the
Python shares it prints are upper bounds; the plain run's total is the
figure to compare with MuJoCo.

With ``--perf`` (Linux ``perf`` installed and permitted) it also samples a
third run's native stacks (``perf record -g``) and gives the share of
``AdvanceTo`` spent in each of Drake's stages of a step (``CPP_STAGES``,
with what they call): where the C++ time goes, which cProfile cannot see.

Writes sap_step_profile_SCENARIO.md and .json into --out.
"""

import argparse
import cProfile
import json
import pstats
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from lift_drake.scenario import load_scenario
from lift_drake.simulation import simulate

HERE = Path(__file__).resolve().parent


def _enclosing_class(filename: str, line: int) -> str | None:
    """The class whose body defines the function at ``line`` (for a
    TemplateSystem's ``Impl``, its template's name)."""
    import ast

    try:
        tree = ast.parse(Path(filename).read_text())
    except (OSError, SyntaxError):
        return None
    for outer in ast.walk(tree):
        for node in ast.iter_child_nodes(outer):
            if isinstance(node, ast.ClassDef) and any(
                    isinstance(item, ast.FunctionDef) and item.lineno == line
                    for item in node.body):
                # A TemplateSystem's class is "Impl" inside its template.
                if node.name == "Impl" and isinstance(outer, ast.FunctionDef):
                    return outer.name
                return node.name
    return None


def _label(key) -> str:
    filename, line, name = key
    owner = _enclosing_class(filename, line)
    if owner:
        name = f"{owner}.{name}"
    path = Path(filename)
    parts = path.parts
    if "lift_drake" in parts:
        where = "/".join(parts[parts.index("lift_drake"):])
    elif "pydrake" in parts:
        where = "/".join(parts[parts.index("pydrake"):])
    else:
        where = path.name
    return f"{where}:{line} {name}"


def profile(scenario) -> dict:
    plain = time.perf_counter()
    result = simulate(scenario)
    plain = time.perf_counter() - plain
    profiler = cProfile.Profile()
    profiler.enable()
    simulate(scenario)
    profiler.disable()
    stats = pstats.Stats(profiler).stats
    advance = [key for key in stats if key[2].endswith("AdvanceTo")
               or "AdvanceTo" in key[2]]
    total = sum(stats[key][3] for key in advance)
    callbacks = {}
    for key, (_, _, _, cumulative, callers) in stats.items():
        if any(caller in advance for caller in callers):
            callbacks[_label(key)] = cumulative
    steps = round(scenario.duration / scenario.plant.time_step)
    python = sum(callbacks.values())
    rows = sorted(callbacks.items(), key=lambda item: -item[1])
    return {
        "scenario": scenario.name, "duration_s": scenario.duration,
        "time_step_s": scenario.plant.time_step, "steps": steps,
        "plain_wall_s": plain, "plain_build_s": result.build_time,
        "plain_stepping_s": result.wall_time,
        "plain_recording_s": result.record_time,
        "profiled_advance_s": total,
        "per_step_us": {"total (profiled)": 1e6 * total / steps,
                        "Drake's C++ (plant, SAP, C++ systems)":
                            1e6 * (total - python) / steps,
                        **{name: 1e6 * seconds / steps
                           for name, seconds in rows}}}


CPP_STAGES = {
    "the plant's discrete update": "Simulator<double>::HandleDiscreteUpdate",
    "  SAP's results": "SapDriver<double>::CalcSapSolverResults",
    "    the contact problem's build": "SapDriver<double>::"
                                       "CalcContactProblemCache",
    "      free-motion velocities": "SapDriver<double>::"
                                    "CalcFreeMotionVelocities",
    "      SAP's model": "SapModel<double>::SapModel",
    "      the linear dynamics matrix": "SapDriver<double>::"
                                        "CalcLinearDynamicsMatrix",
    "      the ball constraints": "SapDriver<double>::AddBallConstraints",
    "    the solve": "SapSolver<double>::SolveWithGuess",
    "      its model's context, allocated": "SapModel<double>::MakeContext",
    "the loggers' publishing": "Simulator<double>::HandlePublish",
    "advancing time (no continuous state)": "Simulator<double>::"
                                            "IntegrateContinuousState",
    "the next event's time": "System<double>::CalcNextUpdateTime",
    "SymbolicVectorSystems (controller, guides)":
        "SymbolicVectorSystem<double>::EvaluateWithContext",
}
"""Row label -> the Drake function (as perf names it, after ``drake::``'s
namespaces) whose samples, with its callees', make the row."""


def perf_stages(scenario_name: str, duration: float, time_step: float):
    """% of ``Simulator::AdvanceTo``'s samples in each of ``CPP_STAGES``
    (a run of the scenario on the SAP plant under ``perf record -g``), or
    None where perf is missing or not permitted."""
    perf = shutil.which("perf")
    if perf is None:
        return None
    code = ("from lift_drake.scenario import load_scenario\n"
            "from lift_drake.simulation import simulate\n"
            f"s = load_scenario({scenario_name!r}).replace(model='plant', "
            f"duration={duration!r})\n"
            f"s.plant.time_step = {time_step!r}\n"
            "simulate(s)\n")
    with tempfile.TemporaryDirectory() as folder:
        data = str(Path(folder) / "perf.data")
        recorded = subprocess.run(
            [perf, "record", "-F", "499", "-g", "-o", data, sys.executable,
             "-c", code], capture_output=True, text=True)
        if recorded.returncode != 0:
            return None
        report = subprocess.run(
            [perf, "report", "-i", data, "--children", "--sort", "symbol",
             "--stdio", "-g", "none"], capture_output=True, text=True).stdout
    children = {}
    for line in report.splitlines():
        fields = line.split()
        if len(fields) >= 4 and fields[0].endswith("%"):
            while fields[-1] == "-":         # perf's empty columns
                fields.pop()
            symbol = " ".join(fields[3:])
            children.setdefault(symbol, float(fields[0].rstrip("%")))

    def share(name):
        return next((value for symbol, value in children.items()
                     if symbol.split("(")[0].endswith(name)), 0.0)

    advance = share("Simulator<double>::AdvanceTo")
    if not advance:
        return None
    return {label: 100.0 * share(name) / advance
            for label, name in CPP_STAGES.items()}


def markdown(record) -> str:
    lines = [f"# One SAP step of {record['scenario']} "
             f"({record['duration_s']:g} s at {record['time_step_s']:g} s: "
             f"{record['steps']} steps)", "",
             f"Plain run (no profiler): {record['plain_wall_s']:.2f} s for "
             f"the whole simulate(): building {record['plain_build_s']:.2f}"
             f" s, stepping {record['plain_stepping_s']:.2f} s "
             f"({1e6 * record['plain_stepping_s'] / record['steps']:.0f} us"
             f" a step, the chunked advance's checks included), recording "
             f"{record['plain_recording_s']:.2f} s. Under cProfile, per "
             "step: the Python callbacks Drake makes while stepping (with "
             "what they call), and the rest of AdvanceTo:", "",
             "| per step | us |", "|---|---|"]
    for name, us in record["per_step_us"].items():
        lines.append(f"| {name} | {us:.1f} |")
    stages = record.get("cpp_stages_pct")
    if stages:
        lines += ["", "Inside AdvanceTo (`perf record -g` of a third run, "
                  "each stage with what it calls, % of AdvanceTo's "
                  "samples):", "", "| stage | part of | % of a step |",
                  "|---|---|---|"]
        parents = []                 # (depth, label) of the open rows
        for label, pct in stages.items():
            depth = (len(label) - len(label.lstrip())) // 2
            parents = [p for p in parents if p[0] < depth]
            within = parents[-1][1] if parents else "-"
            lines.append(f"| {label.strip()} | {within} | {pct:.1f} |")
            parents.append((depth, label.strip()))
    return "\n".join(lines) + "\n"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="B1")
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--time-step", type=float, default=None,
                        help="the plant's time step (s; default the "
                        "scenario's)")
    parser.add_argument("--perf", action="store_true",
                        help="also sample the C++ stages with Linux perf")
    parser.add_argument("--out", type=Path, default=HERE / "results")
    args = parser.parse_args(argv)
    scenario = load_scenario(args.scenario).replace(
        model="plant", duration=args.duration)
    if args.time_step is not None:
        scenario.plant.time_step = args.time_step
    record = profile(scenario)
    if args.perf:
        record["cpp_stages_pct"] = perf_stages(
            args.scenario, args.duration, scenario.plant.time_step)
    args.out.mkdir(parents=True, exist_ok=True)
    stem = f"sap_step_profile_{scenario.name}"
    (args.out / f"{stem}.json").write_text(
        json.dumps(record, indent=2) + "\n")
    text = markdown(record)
    (args.out / f"{stem}.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
