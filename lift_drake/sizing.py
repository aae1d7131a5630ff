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


def statics_figure(params: LiftParameters, rows, title: str = ""):
    """Holding force (kN, magnitude) and stroke (m) against the platform
    height for one lift."""
    figure, (force, stroke) = plt.subplots(1, 2, figsize=(10, 4))
    h = [r["height"] for r in rows]
    force.plot(h, [abs(r["holding_force"]) / 1e3 for r in rows], "o-")
    force.set_ylabel("|F| holding the lift, eq. (39) (kN)")
    q = params.actuator.symbol
    stroke.plot(h, [r["actuator_position"] for r in rows], "o-")
    stroke.set_ylabel(f"${q}$ (m)")
    for axis in (force, stroke):
        axis.set_xlabel("platform height $h$ (m)")
        axis.grid(True, alpha=0.3)
    figure.suptitle(title or f"{params.stages} stage(s), "
                    f"{params.actuator.type}")
    figure.tight_layout()
    return figure


def sizing_chart(roller: LiftParameters, cylinder: LiftParameters,
                 stages=(1, 2, 3, 4), points: int = 41):
    """The designer's chart: |F| holding the lift against the platform
    height, for each number of stages (``with_stages``), the roller force
    (left) and the cylinder (right), with the stroke each needs."""
    figure, axes = plt.subplots(1, 2, figsize=(11, 4.5), sharey=False)
    for axis, base in zip(axes, (roller, cylinder)):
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


def write_statics(folder, params: LiftParameters, rows) -> list:
    """statics.csv and statics.png, published together into the output
    folder ``folder`` (``lift_drake.outputs``)."""
    from lift_drake.design import statics_csv
    from lift_drake.outputs import publish

    with publish(folder, "statics") as staging:
        staging.write_text("statics.csv", statics_csv(rows))
        save_figure(statics_figure(params, rows),
                    staging.file("statics.png"))
    return staging.published()
