"""The paper's numerical campaign (Section 6) in one call.

``run_campaign(output_dir)`` runs

* cases A1-A3 (Table 10) on the minimal model: Table 8, Figures 4-7;
* cases B1-B3 on the 3D plant (or, ``b_model='redundant'``, on the
  redundant model, as the paper's Table 9 did): Table 9, Figures 8-11;
* the static and dynamic agreement tests of Section 6.4 on every model:
  Figure 13;
* the drive scenarios (``DRIVE_CASES``: the lift on a hydraulic circuit
  and on an electric ball screw) on every model, each an extra section of
  the report;
* the static stability of case B1 on its chassis (``lift_drake.stability``
  with the scenario's illustrative chassis, wind and load cases), a
  section of the report;

and writes into ``output_dir``::

    timeseries/<run>.csv   time histories (t, theta, ..., F_c)
    metrics.json           every run's metrics, the agreement, Table 10
    tables.md              Tables 8-10 and the agreement, as Markdown
    figures/fig04_*.png .. fig13_agreement.png
    diagram_<model>.dot/.png   the closed-loop diagrams (our Figure 12)
    drives/<case>.png      each drive scenario's height and drive signal on
                           every model (its table is in tables.md)
    stability/B1.txt, B1.png   case B1's static stability: margins, wheel
                           reactions and allowed load over its heights
    b1_meshcat.html        case B1 replayed in 3D (Meshcat's own page)
    report.html            all of it on one self-contained page
"""

import importlib.metadata
import json
import os
import platform
import shutil
import subprocess
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from lift_drake import figures
from lift_drake.design import feedback_gains
from lift_drake.diagram import build_diagram, diagram_graphviz
from lift_drake.drives import DRIVES
from lift_drake.io import write_bytes_atomic, write_text_atomic
from lift_drake.metrics import run_metrics
from lift_drake.models import MODELS, model_class
from lift_drake.outputs import publish
from lift_drake.report import write_report
from lift_drake.scenario import AGREEMENT_TESTS, PAPER_CASES, load_scenario
from lift_drake.simulation import simulate_many

REFERENCE_MODEL = "minimal"
"""Section 6.4's dynamic test compares every model with this one."""
DRIVE_CASES = ("B1_hydraulic", "N3_hydraulic", "N3_electric")
"""Scenarios with a hydraulic or an electric drive, each run on every
model (labels '<case>_<model>') and compared with the minimal model's
run."""
STABILITY_CASE = "B1"
"""The scenario whose static stability on its chassis the report shows."""
FIGURES = {  # number: (cases, kind)
    4: ("A", "bar"), 5: ("A", "platform"), 6: ("A", "roller"),
    7: ("A", "forces"), 8: ("B", "bar"), 9: ("B", "platform"),
    10: ("B", "roller"), 11: ("B", "forces"),
}


@dataclass
class CampaignResults:
    """Everything a campaign produced, keyed by run label."""

    output_dir: Path
    runs: dict = field(default_factory=dict)
    """label -> RunResult; labels are case names (A1 ... B3) and
    '<test>_<model>' for the agreement tests."""
    metrics: dict = field(default_factory=dict)
    """label -> RunMetrics."""
    agreement: dict = field(default_factory=dict)
    wall_time: float = 0.0
    tables_markdown: str = ""
    campaign_id: str = ""
    """A random id written into metrics.json and report.html: the files
    of one folder come from one campaign."""
    files: list = field(default_factory=list)
    """Every file the campaign wrote, relative to ``output_dir``."""

    def files_summary(self) -> str:
        """The files written, folders counted: 'report.html, tables.md,
        figures/ (9 files), ...'."""
        top, folders = [], {}
        for name in self.files:
            head, _, rest = name.partition("/")
            if rest:
                folders[head] = folders.get(head, 0) + 1
            else:
                top.append(name)
        order = {"report.html": 0, "tables.md": 1, "metrics.json": 2}
        top.sort(key=lambda n: (order.get(n, 3), n))
        return ", ".join(top + [f"{d}/ ({n} files)"
                                for d, n in sorted(folders.items())])


def _agreement(runs: dict, models) -> dict:
    """Static: max |h - h_e| of each model. Dynamic: max |h - h_minimal|
    over the common samples, for each model other than the minimal one."""
    summary = {"static_max_height_deviation": {},
               "dynamic_max_height_difference_to_minimal": {}}
    for model in models:
        static = runs[f"static_{model}"]
        h_e = static.scenario.lift.physical.final_height
        summary["static_max_height_deviation"][model] = float(
            np.max(np.abs(static["h"] - h_e)))
    reference = (runs[f"dynamic_{REFERENCE_MODEL}"]["h"]
                 if REFERENCE_MODEL in models else None)
    for model in models:
        if model == REFERENCE_MODEL or reference is None:
            continue
        summary["dynamic_max_height_difference_to_minimal"][model] = \
            _max_difference(runs[f"dynamic_{model}"], runs[
                f"dynamic_{REFERENCE_MODEL}"])
    for case in DRIVE_CASES:
        if f"{case}_{REFERENCE_MODEL}" not in runs:
            continue
        summary[f"{case}_max_height_difference_to_minimal"] = {
            model: _max_difference(runs[f"{case}_{model}"],
                                   runs[f"{case}_{REFERENCE_MODEL}"])
            for model in models if model != REFERENCE_MODEL
            and f"{case}_{model}" in runs}
    return summary


def _max_difference(run, reference) -> float:
    """max |h - h_reference| over the samples both runs have (m)."""
    h, h_ref = run["h"], reference["h"]
    n = min(len(h), len(h_ref))
    return float(np.max(np.abs(h[:n] - h_ref[:n])))


def _fmt(value, spec) -> str:
    if value is None:
        return "-"
    if isinstance(value, float) and np.isnan(value):
        return "not settled"
    return format(value, spec)


def tables_markdown(results: CampaignResults) -> str:
    """Tables 8-10 in the paper's layout, plus the agreement tests."""
    lines = []
    header = ("| Case | Rise time (s) | Maximum overshoot (%) | Settling time"
              " (s) | Steady-state error (m) | Computational time (s) |"
              " Peak force (N) |")
    for table, cases in (("Table 8", "A"), ("Table 9", "B")):
        first = results.runs[f"{cases}1"]
        closures = first.constraint_violation is not None
        title = (f"{table}. Metrics of h, "
                 f"{model_class(first.scenario.model).label}")
        lines += [f"**{title}**", "", header + (
            " Max constraint violation (m) |" if closures else ""),
            "|---" * (7 + closures) + "|"]
        for case in PAPER_CASES:
            if not case.startswith(cases) or case not in results.metrics:
                continue
            m = results.metrics[case]
            row = (f"| {case} | {_fmt(m.rise_time, '.4f')} | "
                   f"{_fmt(m.maximum_overshoot, '.3f')} | "
                   f"{_fmt(m.settling_time, '.4f')} | "
                   f"{_fmt(m.steady_state_error, '.3e')} | "
                   f"{_fmt(m.computational_time, '.3f')} | "
                   f"{_fmt(m.peak_control_force, '.4e')} |")
            if closures:
                row += f" {_fmt(m.max_constraint_violation, '.2e')} |"
            lines.append(row)
        lines.append("")
    lines += ["**Table 10. Controller parameters of the cases**", "",
              "| Case | Actuation time T_a (s) | k_c (N/m) | sigma_c (N s/m) |",
              "|---|---|---|---|"]
    for case in PAPER_CASES:
        if case in results.runs:
            lift = results.runs[case].scenario.lift
            k_c, sigma_c = feedback_gains(lift)
            lines.append(f"| {case} | {lift.control.actuation_time:.1f} | "
                         f"{k_c:.4e} | {sigma_c:.4e} |")
    lines += ["", "**Section 6.4 agreement tests (Figure 13)**", "",
              "| Test | Model | Value |", "|---|---|---|"]
    for model, value in results.agreement[
            "static_max_height_deviation"].items():
        lines.append(f"| static: max abs(h - h_e) (m) | {model} | "
                     f"{value:.3e} |")
    for model, value in results.agreement[
            "dynamic_max_height_difference_to_minimal"].items():
        lines.append(f"| dynamic: max abs(h - h_minimal) (m) | {model} | "
                     f"{value:.3e} |")
    for case in DRIVE_CASES:
        lines += drive_table(results, case)
    return "\n".join(lines) + "\n"


def drive_table(results: CampaignResults, case: str) -> list[str]:
    """The Markdown lines of one drive scenario's section: its metrics on
    every model, the drive's peak headline signal (pressure, current) and
    the height's largest difference to the minimal model's run."""
    runs = {label[len(case) + 1:]: run for label, run in results.runs.items()
            if label.startswith(f"{case}_")}
    if not runs:
        return []
    scenario = next(iter(runs.values())).scenario
    column, label, scale = DRIVES.get(scenario.drive.type).headline
    differences = results.agreement.get(
        f"{case}_max_height_difference_to_minimal", {})
    lines = ["", f"**Drive scenario {case}: {scenario.description}**", "",
             f"| Model | Rise time (s) | Maximum overshoot (%) | Settling time"
             f" (s) | Steady-state error (m) | Peak {label} | Peak force (N)"
             f" | max abs(h - h_minimal) (m) | Computational time (s) |",
             "|---" * 9 + "|"]
    for model, run in runs.items():
        m = results.metrics[f"{case}_{model}"]
        peak = float(np.max(np.abs(run[column]))) * scale
        force = float(np.max(np.abs(run.lift_force)))   # the drive's
        lines.append(
            f"| {model} | {_fmt(m.rise_time, '.4f')} | "
            f"{_fmt(m.maximum_overshoot, '.3f')} | "
            f"{_fmt(m.settling_time, '.4f')} | "
            f"{_fmt(m.steady_state_error, '.3e')} | {peak:.4g} | "
            f"{force:.4e} | {_fmt(differences.get(model), '.3e')} | "
            f"{_fmt(m.computational_time, '.3f')} |")
    return lines


def _write_diagram_pictures(output_dir: Path, progress) -> None:
    dot = shutil.which("dot")
    for model in MODELS.names():
        scenario = load_scenario("B1").replace(model=model)
        dot_source = diagram_graphviz(build_diagram(scenario))
        dot_file = output_dir / f"diagram_{model}.dot"
        write_text_atomic(dot_file, dot_source)
        if dot is None:
            continue
        png = subprocess.run([dot, "-Tpng"], input=dot_source.encode(),
                             capture_output=True, check=True).stdout
        write_bytes_atomic(output_dir / f"diagram_{model}.png", png)
    if dot is None:
        progress("  graphviz 'dot' not found: wrote the diagrams' .dot "
                 "sources only (render one with: dot -Tpng -O <file>)")


RECORDING = "b1_meshcat.html"


def _write_stability(output_dir: Path, progress) -> None:
    """Case B1's static stability (``lift-drake stability B1``'s analysis)
    as a text and a figure, for the report."""
    from lift_drake.stability import (analyze_stability, stability_figure,
                                      summary_text)

    progress("static stability of case B1 on its chassis ...")
    result = analyze_stability(load_scenario(STABILITY_CASE))
    write_text_atomic(output_dir / "stability" / f"{STABILITY_CASE}.txt",
                      summary_text(result) + "\n")
    figures.save_figure(stability_figure(result), output_dir / "stability"
                        / f"{STABILITY_CASE}.png")


def _write_recording(output_dir: Path, result, progress) -> str | None:
    """The B1 run replayed on the plant's geometry as a self-contained
    meshcat page; None (and a note) if meshcat cannot start here."""
    from lift_drake.visualization import (animate, quiet_meshcat,
                                          recording_html)

    try:
        meshcat = quiet_meshcat()
    except RuntimeError as e:
        progress(f"  meshcat could not start ({e}); no recording written")
        return None
    animate(result, meshcat)
    write_bytes_atomic(output_dir / RECORDING, recording_html(meshcat))
    return RECORDING


def machine_info() -> dict:
    """What a timing was measured on: CPU model, cores, Python, Drake,
    date (recorded with the campaign's and the benchmarks' figures)."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu": cpu, "cores": os.cpu_count(),
            "python": platform.python_version(),
            "drake": importlib.metadata.version("drake"),
            "date": time.strftime("%Y-%m-%d")}


def campaign_scenarios(models=None, duration: float | None = None,
                       b_model: str = "plant", drives: bool = True):
    """(label, Scenario) of every run of the campaign: the six cases of
    Table 10 (B1-B3 on ``b_model``; the paper's own Table 9 used its
    redundant model), then the two agreement tests and the drive
    scenarios (``DRIVE_CASES``; ``drives`` False: none) on each model.
    ``duration`` shortens every run (None keeps each scenario's own,
    T_s = 10 s); ``models``: the agreement tests' models (None: every
    registered one)."""
    models = MODELS.names() if models is None else models
    jobs = [(case, load_scenario(case)) for case in PAPER_CASES]
    jobs = [(case, s.replace(model=b_model) if case.startswith("B") else s)
            for case, s in jobs]
    for test in (*AGREEMENT_TESTS, *(DRIVE_CASES if drives else ())):
        for model in models:
            jobs.append((f"{test}_{model}",
                         load_scenario(test).replace(model=model,
                                                     name=f"{test}_{model}")))
    if duration is not None:
        jobs = [(label, s.replace(duration=min(duration, s.duration)))
                for label, s in jobs]
    return jobs


def run_campaign(output_dir: str | Path = "output/campaign",
                 duration: float | None = None, models=None,
                 jobs: int | None = None, b_model: str = "plant",
                 drives: bool = True, progress=print) -> CampaignResults:
    """Runs the campaign with ``jobs`` worker processes (None: one per
    core) and writes its outputs (module docstring) into ``output_dir``;
    ``b_model`` is the model of cases B1-B3 (Table 9); ``drives`` False
    leaves out the drive scenarios.

    ``output_dir`` is an output folder (``lift_drake.outputs``): new,
    empty or an earlier campaign's, refused before any work otherwise. The
    outputs are staged inside it and replace the earlier campaign only
    when all are complete: an interrupted or failed campaign leaves the
    previous result as it was; a second campaign on the same folder waits
    for the first."""
    output_dir = Path(output_dir)
    with publish(output_dir, "campaign", replace=True) as staging:
        results = _run_campaign(staging.root, duration, models, jobs,
                                b_model, drives, progress)
    results.output_dir = output_dir
    return results


def _run_campaign(output_dir: Path, duration, models, jobs, b_model,
                  drives, progress) -> CampaignResults:
    models = MODELS.names() if models is None else models
    results = CampaignResults(output_dir=output_dir)
    labelled = campaign_scenarios(models, duration, b_model, drives)
    start = time.perf_counter()
    done = []

    def report(k, result):
        done.append(k)
        label = labelled[k][0]
        progress(f"[{len(done)}/{len(labelled)}] {label}: "
                 f"{result.scenario.model} model, "
                 f"{result.scenario.duration:g} s simulated in "
                 f"{result.wall_time:.2f} s")

    progress(f"running {len(labelled)} simulations ...")
    runs = simulate_many([s for _, s in labelled], jobs, on_done=report)
    for (label, _), result in zip(labelled, runs):
        results.runs[label] = result
        results.metrics[label] = run_metrics(result)
        result.write_csv(output_dir / "timeseries" / f"{label}.csv")

    progress(f"simulations done in {time.perf_counter() - start:.1f} s")
    results.agreement = _agreement(results.runs, models)
    progress("writing figures ...")
    for number, (cases, kind) in FIGURES.items():
        runs = [results.runs[c] for c in PAPER_CASES if c.startswith(cases)]
        label = model_class(runs[0].scenario.model).label
        figure = figures.case_figure(
            runs, kind, f"Figure {number} ({label}): ")
        figures.save_figure(
            figure, output_dir / "figures" / f"fig{number:02d}_{kind}.png")
    figures.save_figure(
        figures.agreement_figure(
            [results.runs[f"static_{m}"] for m in models],
            [results.runs[f"dynamic_{m}"] for m in models],
            REFERENCE_MODEL),
        output_dir / "figures" / "fig13_agreement.png")
    for case in DRIVE_CASES if drives else ():
        runs = [results.runs[f"{case}_{m}"] for m in models]
        figures.save_figure(figures.drive_figure(runs, case),
                            output_dir / "drives" / f"{case}.png")
    _write_stability(output_dir, progress)
    progress("writing diagrams ...")
    _write_diagram_pictures(output_dir, progress)

    results.wall_time = time.perf_counter() - start
    results.tables_markdown = tables_markdown(results)
    write_text_atomic(output_dir / "tables.md", results.tables_markdown)
    table10 = {case: dict(zip(("k_c", "sigma_c"), feedback_gains(
        results.runs[case].scenario.lift)),
        actuation_time=results.runs[case].scenario.lift.control
        .actuation_time) for case in PAPER_CASES}
    machine = machine_info()
    results.campaign_id = uuid.uuid4().hex
    write_text_atomic(output_dir / "metrics.json", json.dumps({
        "campaign_id": results.campaign_id,
        "runs": {label: m.as_dict() for label, m in results.metrics.items()},
        "agreement": results.agreement, "table10": table10,
        "campaign_wall_time": results.wall_time, "machine": machine,
    }, indent=2, allow_nan=True) + "\n")
    progress("writing the B1 recording and the report ...")
    recording = _write_recording(output_dir, results.runs["B1"], progress)
    write_report(output_dir, results.tables_markdown, machine,
                 results.wall_time, recording, results.campaign_id)
    results.files = sorted(str(p.relative_to(output_dir))
                           for p in output_dir.rglob("*") if p.is_file())
    return results
