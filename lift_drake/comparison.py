"""The paper's controller against the tracking controller, with and
without an actuator's force limit (the comparison in docs/guide/scenarios.md).

Both controllers get the same motion time T_a and the same PD gains (the
paper's pole placement, eqs. 72-75): the paper's PD acts on the error from
the *final* position behind a smoothstep *force* feedforward (eq. 60); the
tracking controller's on the error from a smoothstep *motion* of the
platform over T_a, behind the minimal model's inverse dynamics along it.
Every run is measured against that same smoothstep plan of h
(``metrics.motion_metrics``). The limited runs pass the command through
a servo drive ``drive: {type: servo, servo: {max_force: LIMIT}}`` (10 ms
lag).
"""

import copy
import json
from dataclasses import dataclass
from pathlib import Path

from lift_drake.models import model_class
from lift_drake.controllers.plans import smoothstep_plan
from lift_drake.scenario import load_scenario

LIMIT = 2.5e5
"""N per stage: the actuator's force limit of the limited runs (the
holding force grows about as the number of stages: 3.3e5 N at h_0 for
three)."""
BASES = ("A1", "B1", "A1_3stages", "N3_roller")
"""The paper's reference cases (minimal model and SAP plant) and case
A1's lift with three stages (minimal model; N3_roller: the same lift on
the SAP plant)."""
CONTROLLERS = (("paper", "feedforward_feedback"), ("tracking", "tracking"))


@dataclass
class Case:
    base: str
    controller: str
    """'paper' or 'tracking'."""
    limited: bool

    @property
    def label(self) -> str:
        limit = "actuator" if self.limited else "no limit"
        return f"{self.base} {self.controller}, {limit}"

    def scenario(self, duration: float | None = None):
        scenario = load_scenario(self.base)
        changes = dict(name=f"{self.base}_{self.controller}"
                       f"{'_limited' if self.limited else ''}",
                       controller=dict(CONTROLLERS)[self.controller])
        if self.limited:
            drive = copy.deepcopy(scenario.drive)
            drive.type = "servo"
            drive.servo.max_force = LIMIT * scenario.lift.stages
            changes["drive"] = drive
        if duration is not None:
            changes["duration"] = duration
        scenario = scenario.replace(**changes)
        scenario.tracking.plan = "smoothstep"
        return scenario.validate()


def cases() -> list[Case]:
    return [Case(base, controller, limited) for base in BASES
            for controller, _ in CONTROLLERS for limited in (False, True)]


def compare(duration: float | None = None, jobs: int | None = None):
    """Runs every case; returns [(case, RunResult, MotionMetrics)]."""
    from lift_drake.metrics import motion_metrics
    from lift_drake.simulation import simulate_many

    chosen = cases()
    results = simulate_many([c.scenario(duration) for c in chosen],
                            jobs=jobs)
    rows = []
    for case, result in zip(chosen, results):
        lift = result.scenario.lift
        plan = smoothstep_plan(lift.physical.initial_height,
                               lift.physical.final_height,
                               lift.control.actuation_time)
        rows.append((case, result, motion_metrics(result, plan)))
    return rows


COLUMNS = (("rise_time", "rise (s)", ".3f", 1.0),
           ("maximum_overshoot", "overshoot (%)", ".3f", 1.0),
           ("settling_time", "settling (s)", ".3f", 1.0),
           ("peak_force", "peak force (kN)", ".1f", 1e-3),
           ("peak_force_rate", "peak force rate (MN/s)", ".2f", 1e-6),
           ("peak_acceleration", "peak acceleration (m/s^2)", ".2f", 1.0),
           ("rms_tracking_error", "RMS error from the plan (mm)", ".3f",
            1e3),
           ("actuator_energy", "actuator energy (kJ)", ".2f", 1e-3))


def table(rows) -> str:
    """The comparison as a Markdown table."""
    lines = ["| case | " + " | ".join(c[1] for c in COLUMNS) + " |",
             "|---|" + "---|" * len(COLUMNS)]
    for case, _, metrics in rows:
        values = metrics.as_dict()
        lines.append(f"| {case.label} | " + " | ".join(
            format(values[key] * scale, fmt)
            for key, _, fmt, scale in COLUMNS) + " |")
    return "\n".join(lines)


def figure(rows):
    """h(t) and F(t) of every case, one column per base case."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, len(BASES), sharex=True,
                             figsize=(3.8 * len(BASES), 6.5))
    styles = {("paper", False): ("C0", "-"), ("paper", True): ("C0", "--"),
              ("tracking", False): ("C3", "-"),
              ("tracking", True): ("C3", "--")}
    for column, base in enumerate(BASES):
        top, bottom = axes[0, column], axes[1, column]
        kind = "model"
        for case, result, _ in rows:
            if case.base != base:
                continue
            color, style = styles[(case.controller, case.limited)]
            force = result.lift_force
            limit = LIMIT * result.scenario.lift.stages
            label = case.label.split(", ", 1)[0].split(" ", 1)[1] + (
                f", |F| <= {limit / 1e3:.0f} kN" if case.limited else "")
            top.plot(result.time, result["h"], color=color, ls=style,
                     label=label)
            bottom.plot(result.time, force / 1e3, color=color, ls=style)
            kind = model_class(result.scenario.model).label
        top.set_title(f"{base} ({kind})", fontsize=10)
        top.set_ylabel("h (m)")
        bottom.set_ylabel("F (kN)")
        bottom.set_xlabel("t (s)")
        bottom.set_xlim(0, 4)
        for axis in (top, bottom):
            axis.grid(True, alpha=0.3)
        top.legend(fontsize=8)
    fig.tight_layout()
    return fig


def write_comparison(rows, folder) -> list[Path]:
    """comparison.md, comparison.json and comparison.png, published
    together into the output folder ``folder`` (``lift_drake.outputs``)."""
    from lift_drake.figures import save_figure
    from lift_drake.outputs import publish

    with publish(folder, "comparison") as staging:
        staging.write_text("comparison.md", table(rows) + "\n")
        staging.write_text("comparison.json", json.dumps(
            [{"case": case.label, **metrics.as_dict()}
             for case, _, metrics in rows], indent=2))
        save_figure(figure(rows), staging.file("comparison.png"))
    return staging.published()
