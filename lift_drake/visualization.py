"""Meshcat pictures of any model's run.

The SDF plant draws itself live (``build_diagram(scenario, meshcat)``).
``animate(result, meshcat)`` replays any run on the plant's geometry: a run
that recorded ``plant_positions`` (the SAP and the continuous plant) with
its own coordinates, the others in the consistent configuration of the
run's platform height h(t); so a meshcat recording
(``Meshcat.StaticHtml()``) can be saved for every model. A lift on
cylinders has them drawn between their pins (``CylinderDrawing``).
"""

import gc
import threading

import numpy as np
from pydrake.geometry import (Cylinder, MeshcatVisualizer,
                              MeshcatVisualizerParams, Rgba)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import DiagramBuilder

from lift_drake.models.plant import AddLiftPlant


_KEPT: list = []
"""(thread, Meshcat) for each Meshcat ``quiet_meshcat`` made, kept until
its next call in that thread or the process's end. Drake aborts the
process when a Meshcat is destroyed in another thread than its own
(meshcat.cc: ``IsThread(main_thread_id_)``), and the diagrams that hold
one are reference cycles, freed by the garbage collector in whichever
thread it runs: once, in a test worker, Dask's event-loop thread, which
killed the worker."""


def _release_kept() -> None:
    """Frees the Meshcats this thread made before: first the cycles that
    hold them, collected here, then the last references."""
    mine = [k for k, (thread, _) in enumerate(_KEPT)
            if thread is threading.current_thread()]
    if not mine:
        return
    gc.collect()
    for k in reversed(mine):
        del _KEPT[k]


def quiet_meshcat():
    """A new Meshcat server, without Drake's "listening at" log line (its
    URL dies with the process; the command line prints it when it is of
    use, for --meshcat). It lives until the next call in this thread
    (``_KEPT``)."""
    import logging

    from pydrake.geometry import Meshcat

    _release_kept()
    logger = logging.getLogger("drake")
    level = logger.level
    logger.setLevel(logging.WARNING)
    try:
        meshcat = Meshcat()
    finally:
        logger.setLevel(level)
    _KEPT.append((threading.current_thread(), meshcat))
    return meshcat


CAMERA_FIELD_OF_VIEW = 75.0
"""Degrees: Meshcat's default camera's vertical field of view (three.js's
default)."""


def frame_lift(meshcat, lift) -> None:
    """Points meshcat's camera at the whole lift at its highest point (any
    N, any size): from the front-left and a little above, at the distance
    at which the sphere around it (the raised height with its payload, the
    bars' span at h_0, the platform's width) fills the view's height."""
    span = max(lift.L * np.cos(lift.theta_0), lift.geometry.platform_length)
    # The platform's top at h_e and the payload's box on it (drawn 0.4 W
    # high, sdf_model._add_load), with a margin.
    height = lift.physical.final_height + 0.6 * lift.geometry.platform_width
    target = np.array([span / 2, 0.0, height / 2])
    # The sphere around that box within 95 % of the view cone's half-angle.
    radius = np.linalg.norm([span, lift.geometry.platform_width, height]) / 2
    distance = radius / (0.95 * np.sin(np.radians(CAMERA_FIELD_OF_VIEW) / 2))
    direction = np.array([0.55, -0.75, 0.35])
    meshcat.SetCameraPose(target + distance * direction
                          / np.linalg.norm(direction), target)


CYLINDER_PATH = "lift_drake/cylinders"
"""Where the cylinders are drawn in meshcat's scene tree."""
CYLINDER_COLOR = Rgba(0.15, 0.35, 0.75, 1.0)
ROD_COLOR = Rgba(0.75, 0.75, 0.78, 1.0)


class CylinderDrawing:
    """The lift's cylinders (``actuator.type: cylinder``) drawn in meshcat
    between their pins, as visuals without bodies (the model's cylinder is
    a massless two-force member, ``mechanism.Actuation``): a barrel from the
    ground pin G of the cylinder's closed length, and a rod from the bar's
    pin P toward G that reaches into the barrel at the full stroke. Radii
    scale with the closed length (barrel 1/25 of it, rod half the
    barrel). ``update`` places them for the plant's configuration."""

    def __init__(self, meshcat, lift):
        from lift_drake.mechanism import lift_mechanism

        self.meshcat, self.params = meshcat, lift.params
        actuator = lift.params.actuator
        self.cylinders = []
        if actuator.type != "cylinder":
            return
        mechanism = lift_mechanism(lift.params)
        plant = lift.plant
        closed, stroke = (actuator.closed_length,
                          actuator.open_length - actuator.closed_length)
        self.barrel = closed
        self.rod = min(stroke + 0.1 * closed, closed)
        radius = closed / 25
        for k, actuation in enumerate(mechanism.actuators):
            body = plant.GetBodyByName(
                mechanism.bodies[actuation.body - 1].name)
            path = f"{CYLINDER_PATH}/{k}"
            meshcat.SetObject(f"{path}/barrel", Cylinder(radius, closed),
                              CYLINDER_COLOR)
            meshcat.SetObject(f"{path}/rod", Cylinder(radius / 2, self.rod),
                              ROD_COLOR)
            self.cylinders.append(
                (path, body, np.reshape(actuation.point, (3, 1)),
                 np.asarray(actuation.anchor, float)))

    def update(self, plant, plant_context, time=None) -> None:
        """Places every cylinder for the configuration in
        ``plant_context``; with ``time``, as a frame of the recording."""
        for path, body, point, anchor in self.cylinders:
            P = plant.CalcPointsPositions(plant_context, body.body_frame(),
                                          point, plant.world_frame())[:, 0]
            line = P - anchor
            unit = line / np.linalg.norm(line)
            R = RotationMatrix.MakeFromOneVector(unit, 2)  # its axis: z
            for part, start, sign, length in (
                    ("barrel", anchor, 1.0, self.barrel),
                    ("rod", P, -1.0, self.rod)):
                centre = start + sign * unit * length / 2
                self.meshcat.SetTransform(f"{path}/{part}",
                                          RigidTransform(R, centre), time)


def animate(result, meshcat, frame_rate: float = 30.0) -> int:
    """Records ``result`` (a RunResult) into ``meshcat`` at ``frame_rate``
    frames per second of simulated time; returns the number of frames."""
    if not frame_rate > 0:
        raise ValueError(f"frame_rate = {frame_rate!r} is invalid: must be "
                         "> 0")
    builder = DiagramBuilder()
    lift = AddLiftPlant(builder, result.scenario.lift)
    MeshcatVisualizer.AddToBuilder(
        builder, lift.scene_graph, meshcat,
        MeshcatVisualizerParams(publish_period=1.0 / frame_rate))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = lift.plant.GetMyContextFromRoot(context)
    times = np.arange(result.time[0], result.time[-1] + 1e-12,
                      1.0 / frame_rate)
    recorded = result.signal("plant_positions")
    if recorded is not None:
        # The plant models' own coordinates: the run exactly as it went.
        frames = [recorded[k] for k in np.searchsorted(
            result.time, times - 1e-12).clip(0, len(result.time) - 1)]
    else:
        frames = [lift.consistent_positions(h)
                  for h in np.interp(times, result.time, result["h"])]
    frame_lift(meshcat, result.scenario.lift)
    cylinders = CylinderDrawing(meshcat, lift)
    meshcat.StartRecording(frames_per_second=frame_rate,
                           set_visualizations_while_recording=False)
    for t, q in zip(times, frames):
        context.SetTime(t)
        lift.plant.SetPositions(plant_context, q)
        diagram.ForcedPublish(context)
        cylinders.update(lift.plant, plant_context, t)
    meshcat.StopRecording()
    meshcat.PublishRecording()
    return len(times)


RECORDING_SIGNATURE = b"<!-- written by lift_drake: a meshcat recording -->"
"""The line a recording of ours carries after its doctype: how
``io.write_owned_file`` recognises a recording it may replace."""


def recording_html(meshcat) -> bytes:
    """The meshcat page of what ``meshcat`` shows (and its recording),
    self-contained, signed with RECORDING_SIGNATURE."""
    page = meshcat.StaticHtml()
    head, newline, rest = page.partition("\n")
    if not head.lower().startswith("<!doctype"):
        head, newline, rest = "", "", page
    return (head + newline + RECORDING_SIGNATURE.decode() + "\n"
            + rest).encode("utf-8")
