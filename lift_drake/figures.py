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
import numpy as np  # noqa: E402

from lift_drake.io import write_bytes_atomic  # noqa: E402
from lift_drake.models import model_class  # noqa: E402

LINE_STYLES = ("-", "--", ":")

# (figure kind, panels of (column, y label, scale))
PANELS = {
    "bar": [("theta", r"$\theta$ (rad)", 1.0),
            ("theta_dot", r"$\dot\theta$ (rad/s)", 1.0)],
    "platform": [("h", "$h$ (m)", 1.0), ("h_dot", r"$\dot h$ (m/s)", 1.0)],
    "roller": [("s", "$s$ (m)", 1.0), ("s_dot", r"$\dot s$ (m/s)", 1.0)],
    "forces": [("feedforward_force", "$F_{c,FF}$ (kN)", 1e-3),
               ("feedback_force", "$F_{c,FB}$ (kN)", 1e-3),
               ("control_force", "$F_c$ (kN)", 1e-3)],
}
"""Forces are drawn in kN, the rest in SI units."""
TITLES = {
    "bar": "Angular displacement and velocity of the bar",
    "platform": "Vertical displacement and velocity of the platform",
    "roller": "Horizontal displacement and velocity of the roller",
    "forces": "Feedforward, feedback and total control force (negative in "
              "the paper's convention: F_c < 0 pushes roller A toward O)",
}
TRANSIENT = 0.5
"""Seconds shown in the right-hand column: the paper's controller does
its work in the first 0.3 s of the 10 s runs."""


PNG_SIGNATURE = b"lift_drake"
"""What every PNG of ours carries in its 'Software' text chunk, near its
start: how ``io.write_owned_file`` recognises a figure it may replace."""


def figure_png(figure) -> bytes:
    """``figure`` as PNG bytes (closing it), signed in its 'Software'
    text chunk."""
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=110,
                   metadata={"Software": PNG_SIGNATURE.decode()})
    plt.close(figure)
    return buffer.getvalue()


def save_figure(figure, filename) -> None:
    """Saves ``figure`` as PNG atomically and closes it (inside an output
    folder or its staging: ``lift_drake.outputs``)."""
    write_bytes_atomic(filename, figure_png(figure))


def save_figure_file(figure, filename) -> None:
    """Saves ``figure`` to a file named on the command line: atomically,
    replacing only a figure of ours (``io.write_owned_file``)."""
    from lift_drake.io import write_owned_file

    write_owned_file(filename, figure_png(figure), PNG_SIGNATURE)


def _style(axis, label: str, ylabel: str | None) -> None:
    """The one axis style of every figure: grid, panel label (a), (b) ...
    in the upper left, no offset on the tick labels."""
    axis.grid(True, alpha=0.3)
    if axis.get_yscale() == "linear":
        axis.ticklabel_format(axis="y", useOffset=False, style="plain")
    axis.text(0.015, 0.96, f"({label})", transform=axis.transAxes,
              va="top", ha="left", fontweight="bold")
    if ylabel:
        axis.set_ylabel(ylabel)


def case_figure(results, kind: str, title_prefix: str = ""):
    """One of Figures 4-11: ``kind`` in PANELS, one line per result; the
    left column the whole run, the right one its first TRANSIENT seconds
    (where the force peaks of the paper's controller are)."""
    panels = PANELS[kind]
    figure, axes = plt.subplots(len(panels), 2, sharex="col",
                                figsize=(10, 2.4 * len(panels) + 0.8),
                                gridspec_kw={"width_ratios": [3, 2]})
    letters = iter("abcdefghij")
    for row, (column, label, scale) in zip(axes, panels):
        for axis in row:
            for style, result in zip(LINE_STYLES * 3, results):
                axis.plot(result.time, scale * result[column], style,
                          color="k", linewidth=1.2,
                          label=f"Case {result.scenario.name}")
        row[1].set_xlim(0.0, min(TRANSIENT, max(r.time[-1]
                                                for r in results)))
        _style(row[0], next(letters), label)
        _style(row[1], next(letters), None)
    axes[0, 0].legend(loc="lower right")
    axes[0, 0].set_title("whole run", fontsize=10)
    axes[0, 1].set_title(f"first {TRANSIENT:g} s", fontsize=10)
    for axis in axes[-1]:
        axis.set_xlabel("$t$ (s)")
    figure.suptitle(f"{title_prefix}{TITLES[kind]}")
    figure.tight_layout()
    return figure


def agreement_figure(static_results, dynamic_results,
                     reference_model: str = "minimal"):
    """Figure 13: platform height in the static (a) and dynamic (b) tests,
    one marked line per model, and (c) each model's |h - h_reference| in
    the dynamic test, where (b)'s curves lie on each other."""
    reference = next((r for r in dynamic_results
                      if r.scenario.model == reference_model), None)
    figure, axes = plt.subplots(1, 2 + (reference is not None),
                                figsize=(16 if reference else 11, 4))
    for axis, results, (label, title) in (
            (axes[0], static_results, ("a", "static test")),
            (axes[1], dynamic_results, ("b", "dynamic test"))):
        for result in results:
            model = result.scenario.model
            every = max(1, len(result.time) // 20)
            axis.plot(result.time, result["h"], "-",
                      marker=model_class(model).marker,
                      markevery=every, markerfacecolor="none",
                      label=model_class(model).label)
        axis.set_title(title)
        axis.set_xlabel("$t$ (s)")
        _style(axis, label, "$h$ (m)")
        axis.legend(loc="best")
    if reference is not None:
        axis = axes[2]
        for k, result in enumerate(dynamic_results):
            model = result.scenario.model
            if result is reference:
                continue
            n = min(len(result.time), len(reference.time))
            difference = np.abs(result["h"][:n] - reference["h"][:n])
            axis.semilogy(result.time[:n], np.maximum(difference, 1e-16),
                          "-", color=f"C{k}",    # (b)'s colour of the model
                          marker=model_class(model).marker,
                          markevery=max(1, n // 20), markerfacecolor="none",
                          label=model_class(model).label)
        axis.set_title("dynamic test: difference from the "
                       f"{model_class(reference_model).label}")
        axis.set_xlabel("$t$ (s)")
        _style(axis, "c", r"$|h - h_{reference}|$ (m)")
        axis.legend(loc="best", fontsize=8)
    figure.suptitle("Vertical displacement of the platform: model agreement")
    figure.tight_layout()
    return figure


def drive_figure(results, case: str):
    """A drive scenario on every model: the platform's height (a), the
    force the drive applies (b) and its headline signal (c: the load
    chamber's pressure, the motor's current; ``LiftDrive.headline``), one
    marked line per model."""
    from lift_drake.drives import DRIVES

    column, label, scale = DRIVES.get(
        results[0].scenario.drive.type).headline
    panels = (("a", "$h$ (m)", lambda r: r["h"]),
              ("b", "force on the lift (kN)", lambda r: 1e-3 * r.lift_force),
              ("c", label, lambda r: scale * r[column]))
    figure, axes = plt.subplots(len(panels), 1, sharex=True,
                                figsize=(9, 2.4 * len(panels) + 0.8))
    for axis, (letter, ylabel, value) in zip(axes, panels):
        for result in results:
            model = result.scenario.model
            axis.plot(result.time, value(result), "-",
                      marker=model_class(model).marker,
                      markevery=max(1, len(result.time) // 20),
                      markerfacecolor="none", label=model_class(model).label)
        _style(axis, letter, ylabel)
    axes[0].legend(loc="best")
    axes[-1].set_xlabel("$t$ (s)")
    figure.suptitle(f"Drive scenario {case} on every model")
    figure.tight_layout()
    return figure
