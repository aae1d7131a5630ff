"""The paper's figures (4-11 and 13) from RunResults, as PNG.

Line styles follow the paper: the first case of a group solid, the second
dashed, the third dotted; Figure 13 marks each model with its class's
``marker`` (the minimal model triangles, the redundant-coordinate model
squares, the 3D plant, the paper's Simscape model, circles).
"""

import io

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from lift_drake.io import write_bytes_atomic  # noqa: E402
from lift_drake.models import model_class  # noqa: E402

LINE_STYLES = ("-", "--", ":")

# (figure kind, panels of (column, y label))
PANELS = {
    "bar": [("theta", r"$\theta$ (rad)"),
            ("theta_dot", r"$\dot\theta$ (rad/s)")],
    "platform": [("h", "$h$ (m)"), ("h_dot", r"$\dot h$ (m/s)")],
    "roller": [("s", "$s$ (m)"), ("s_dot", r"$\dot s$ (m/s)")],
    "forces": [("feedforward_force", "$F_{c,FF}$ (N)"),
               ("feedback_force", "$F_{c,FB}$ (N)"),
               ("control_force", "$F_c$ (N)")],
}
TITLES = {
    "bar": "Angular displacement and velocity of the bar",
    "platform": "Vertical displacement and velocity of the platform",
    "roller": "Horizontal displacement and velocity of the roller",
    "forces": "Feedforward, feedback and total control force",
}


def save_figure(figure, filename) -> None:
    """Saves ``figure`` as PNG atomically and closes it."""
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=110)
    plt.close(figure)
    write_bytes_atomic(filename, buffer.getvalue())


def case_figure(results, kind: str, title_prefix: str = ""):
    """One of Figures 4-11: ``kind`` in PANELS, one line per result."""
    panels = PANELS[kind]
    figure, axes = plt.subplots(len(panels), 1, sharex=True,
                                figsize=(7, 2.4 * len(panels) + 0.6))
    for axis, (column, label) in zip(axes, panels):
        for style, result in zip(LINE_STYLES * 3, results):
            axis.plot(result.time, result[column], style, color="k",
                      linewidth=1.2,
                      label=f"Case {result.scenario.name}")
        axis.set_ylabel(label)
        axis.grid(True, alpha=0.3)
    axes[0].legend(loc="best")
    axes[-1].set_xlabel("$t$ (s)")
    figure.suptitle(f"{title_prefix}{TITLES[kind]}")
    figure.tight_layout()
    return figure


def agreement_figure(static_results, dynamic_results):
    """Figure 13: platform height in the static (a) and dynamic (b) tests,
    one marked line per model."""
    figure, axes = plt.subplots(1, 2, figsize=(11, 4))
    for axis, results, title in (
            (axes[0], static_results, "(a) static test"),
            (axes[1], dynamic_results, "(b) dynamic test")):
        for result in results:
            model = result.scenario.model
            every = max(1, len(result.time) // 20)
            axis.plot(result.time, result["h"], "-",
                      marker=model_class(model).marker,
                      markevery=every, markerfacecolor="none",
                      label=model_class(model).label)
        axis.set_title(title)
        axis.set_xlabel("$t$ (s)")
        axis.set_ylabel("$h$ (m)")
        axis.grid(True, alpha=0.3)
        axis.legend(loc="best")
    figure.suptitle("Vertical displacement of the platform: model agreement")
    figure.tight_layout()
    return figure
