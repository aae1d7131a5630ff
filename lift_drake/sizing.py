"""Sizing an actuator: its holding force and stroke over the height range.

``statics_rows(params)`` is eq. (39) generalized (``design.statics_table``:
any number of stages, the roller force or a cylinder) over the lift's own
range h_0 .. h_e; ``statics_figure`` draws it for one lift, and
``sizing_chart`` draws the designer's chart: the holding force against the
platform height for N = 1 .. 4 stages with each actuator
(``scripts/sizing_chart.py`` writes ``docs/sizing_chart.png``).

A cylinder's force is largest at the bottom of the stroke: F(theta) =
m_e g L cos(theta) / (dl/dtheta), and with the pins G = (x_G, z_G) and
P = d (cos, sin) the lever is dl/dtheta = d (x_G sin(theta) - z_G
cos(theta)) / l, which vanishes as theta -> 0 for a ground pin level with
O (z_G = 0): the lift's weight acts through the smallest lever where the
cylinder lies flattest.
"""

import copy
import math

import numpy as np

from lift_drake.design import statics_table
from lift_drake.figures import plt, save_figure
from lift_drake.parameters import LiftParameters


def lift_range(params: LiftParameters, points: int = 11) -> np.ndarray:
    """``points`` heights evenly from h_0 to h_e (the lift's stroke)."""
    p = params.physical
    return np.linspace(p.initial_height, p.final_height, points)


def statics_rows(params: LiftParameters, heights=None,
                 points: int = 11) -> list[dict]:
    """``design.statics_table`` at ``heights`` (default: ``lift_range``)."""
    heights = lift_range(params, points) if heights is None else heights
    return statics_table(params, [float(h) for h in heights])


def with_stages(params: LiftParameters, stages: int) -> LiftParameters:
    """``params`` with ``stages`` stages and the same bar angles: h_0 and
    h_e scaled by stages / N (each stage rises as the original one)."""
    lift = copy.deepcopy(params)
    scale = stages / params.stages
    lift.geometry.stages = stages
    lift.physical.initial_height *= scale
    lift.physical.final_height *= scale
    return lift.validate()


def lift_title(params: LiftParameters, name: str = "") -> str:
    """'NAME: 3 stages of 1.2 m bars, cylinder G = (0.9, 0) m, d = 0.6 m,
    2000 kg'."""
    a = params.actuator
    actuator = ("the paper's roller force on A" if a.type == "roller" else
                f"cylinder G = ({a.base_pin[0]:g}, {a.base_pin[1]:g}) m, "
                f"d = {a.bar_pin_distance:g} m")
    stages = f"{params.stages} stage" + ("s" if params.stages > 1 else "")
    return (f"{name + ': ' if name else ''}{stages} of "
            f"{params.L:g} m bars, {actuator}, "
            f"{params.inertia.load_mass:g} kg payload")


def statics_figure(params: LiftParameters, rows, title: str = "",
                   scenario=None):
    """Holding force (kN, magnitude, the whole lift's) and the actuated
    coordinate (m) against the platform height for one lift: the
    payload's curve and the empty platform's, h_0 and h_e marked, the
    cylinder's closed and open lengths, and the drive's own axis (a
    hydraulic chamber's pressure, a motor's torque) when ``scenario``
    has one."""
    from lift_drake.design import equilibrium_force_at_height

    figure, (force, stroke) = plt.subplots(1, 2, figsize=(11, 4.2))
    h = np.array([r["height"] for r in rows])
    force.plot(h, [abs(r["holding_force"]) / 1e3 for r in rows], "o-",
               label=f"{params.inertia.load_mass:g} kg payload")
    if params.inertia.load_mass > 0:
        empty = copy.deepcopy(params)
        empty.inertia.load_mass = 0.0
        force.plot(h, [abs(equilibrium_force_at_height(empty, x)) / 1e3
                       for x in h], "--", label="empty platform")
    force.set_ylabel("|F| holding the whole lift, eq. (39) (kN)")
    q = params.actuator.symbol
    stroke.plot(h, [r["actuator_position"] for r in rows], "o-",
                label=f"${q}(h)$")
    a = params.actuator
    if a.type == "cylinder":
        for value, label in ((a.closed_length, "closed length"),
                             (a.open_length, "open length")):
            stroke.axhline(value, color="C3", ls=":", lw=1)
            stroke.annotate(label, (h[0], value), fontsize=7, color="C3",
                            va="bottom")
    stroke.set_ylabel(f"${q}$ (m)")
    for axis in (force, stroke):
        for value, label in ((params.physical.initial_height, "$h_0$"),
                             (params.physical.final_height, "$h_e$")):
            axis.axvline(value, color="0.5", ls="--", lw=0.8)
            axis.annotate(label, (value, 1.0), xycoords=("data",
                                                         "axes fraction"),
                          fontsize=8, ha="center", va="bottom")
        axis.set_xlabel("platform height $h$ (m)")
        axis.grid(True, alpha=0.3)
        axis.legend(fontsize=8, loc="best")
    _drive_axis(force, scenario)
    figure.suptitle(title or lift_title(
        params, scenario.name if scenario is not None else ""), fontsize=10)
    figure.tight_layout()
    return figure


def _drive_axis(axis, scenario) -> None:
    """A right axis on a holding-force axis (kN) in the unit of the
    scenario's drive (``LiftDrive.force_axis``: a hydraulic chamber's
    pressure, a motor's torque); none for the ideal force or no
    scenario."""
    if scenario is None:
        return
    from lift_drake.drives import DRIVES

    found = DRIVES.get(scenario.drive.type).force_axis(scenario)
    if found is not None:
        label, per_kilonewton = found
        axis.secondary_yaxis("right", functions=(
            lambda kN: kN * per_kilonewton,
            lambda value: value / per_kilonewton)).set_ylabel(label)


def sizing_chart(roller: LiftParameters, cylinder: LiftParameters,
                 stages=(1, 2, 3, 4), points: int = 41, drives=(None, None)):
    """The designer's chart: |F| holding the lift against the platform
    height, for each number of stages (``with_stages``), the roller force
    (left) and the cylinder (right), with the stroke each needs.
    ``drives``: a scenario per panel whose drive gives that panel a right
    axis (the chamber pressure of its bore, a motor's torque)."""
    figure, axes = plt.subplots(1, 2, figsize=(11, 4.5), sharey=False)
    for axis, base, drive in zip(axes, (roller, cylinder), drives):
        _drive_axis(axis, drive)
        for n in stages:
            lift = with_stages(base, n)
            rows = statics_rows(lift, points=points)
            stroke = abs(rows[-1]["actuator_position"]
                         - rows[0]["actuator_position"])
            axis.plot([r["height"] for r in rows],
                      [abs(r["holding_force"]) / 1e3 for r in rows],
                      label=f"N = {n}: {rows[0]['height']:.1f}-"
                      f"{rows[-1]['height']:.1f} m, stroke {stroke:.3f} m")
        axis.set_xlabel("platform height $h$ (m)")
        axis.set_ylabel("|F| holding the lift, eq. (39) (kN)")
        axis.grid(True, alpha=0.3)
        axis.legend(fontsize=8)
        if base.actuator.type == "roller":
            axis.set_title("roller force on A (the paper's)")
        else:
            (x_G, z_G), d = base.actuator.base_pin, \
                base.actuator.bar_pin_distance
            axis.set_title(f"cylinder, G = ({x_G:g}, {z_G:g}) m, d = {d:g} m"
                           " (total of both)")
    figure.suptitle("Actuator sizing: the force that holds the lift at "
                    "rest, N stages of the paper's lift")
    figure.tight_layout()
    return figure


def drive_sizing(scenario, rows) -> dict:
    """The scenario's drive's needs at each row's height (``LiftDrive.
    sizing``: a hydraulic drive's pressure, relief margin and flow, an
    electric one's motor torque and speed) as column -> unit, the values
    added to the rows; {} for the ideal force or no scenario."""
    if scenario is None:
        return {}
    from lift_drake.drives import DRIVES

    drive = DRIVES.get(scenario.drive.type)
    units = {}
    for row in rows:
        for name, (value, unit) in drive.sizing(
                scenario, row["height"], row["holding_force"]).items():
            row[name] = value
            units[name] = unit
    return units


def drive_sizing_text(scenario, rows, units: dict) -> str:
    """The drive's columns as a table (MPa, L/min, N m, rpm)."""
    shown = {"Pa": (1e-6, "MPa"), "m^3/s": (6e4, "L/min"),
             "rad/s": (60 / (2 * math.pi), "rpm")}
    names = list(units)
    header = "   h (m)" + "".join(
        f"{name.replace('_', ' ') + ' (' + shown.get(units[name], (1, units[name]))[1] + ')':>24s}"
        for name in names)
    lines = [f"the {scenario.drive.type} drive ({scenario.name}) at the "
             f"plan's {planned(scenario):g} m/s:", header]
    for row in rows:
        lines.append(f"{row['height']:8.3f}" + "".join(
            f"{row[name] * shown.get(units[name], (1, ''))[0]:24.4g}"
            for name in names))
    return "\n".join(lines)


def planned(scenario) -> float:
    from lift_drake.drives import planned_speed

    return planned_speed(scenario)


def write_statics(folder, params: LiftParameters, rows, scenario=None,
                  drive: dict | None = None) -> list:
    """statics.csv and statics.png, published together into the output
    folder ``folder`` (``lift_drake.outputs``); with a drive's columns
    (``drive_sizing``) in the CSV (SI units) and its axis on the figure."""
    from lift_drake.design import statics_csv
    from lift_drake.outputs import publish

    with publish(folder, "statics") as staging:
        staging.write_text("statics.csv", statics_csv(rows, drive or {}))
        save_figure(statics_figure(params, rows, scenario=scenario),
                    staging.file("statics.png"))
    return staging.published()
