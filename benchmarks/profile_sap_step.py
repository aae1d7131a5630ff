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

Writes sap_step_profile_SCENARIO.md and .json into --out.
"""

import argparse
import cProfile
import json
import pstats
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
    return "\n".join(lines) + "\n"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="B1")
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--out", type=Path, default=HERE / "results")
    args = parser.parse_args(argv)
    scenario = load_scenario(args.scenario).replace(
        model="plant", duration=args.duration)
    record = profile(scenario)
    args.out.mkdir(parents=True, exist_ok=True)
    stem = f"sap_step_profile_{scenario.name}"
    (args.out / f"{stem}.json").write_text(
        json.dumps(record, indent=2) + "\n")
    text = markdown(record)
    (args.out / f"{stem}.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
