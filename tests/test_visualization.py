"""meshcat's camera frames the whole lift (``visualization.frame_lift``)."""

import numpy as np
import pytest

from lift_drake.scenario import load_scenario
from lift_drake.sizing import with_stages
from lift_drake.visualization import CAMERA_FIELD_OF_VIEW, frame_lift


class CameraProbe:
    """Stands in for Meshcat: keeps the pose it is given."""

    def SetCameraPose(self, camera, target):
        self.camera, self.target = np.asarray(camera), np.asarray(target)


@pytest.mark.parametrize("stages", [1, 4])
def test_the_camera_sees_the_whole_raised_lift(stages):
    """Every corner of the box holding the lift at h_e with its payload
    (the bars' span at h_0 in x, the platform's width in y) lies inside
    the camera's view cone: the default camera showed only the bottom stage
    of a 3 m lift."""
    lift = with_stages(load_scenario("B1").lift, stages)
    probe = CameraProbe()
    frame_lift(probe, lift)
    span = lift.L * np.cos(lift.theta_0)
    top = lift.physical.final_height + 0.4 * lift.geometry.platform_width
    half = lift.geometry.platform_width / 2
    axis = probe.target - probe.camera
    axis /= np.linalg.norm(axis)
    for x in (0.0, span):
        for y in (-half, half):
            for z in (0.0, top):
                ray = np.array([x, y, z]) - probe.camera
                angle = np.degrees(np.arccos(ray @ axis / np.linalg.norm(ray)))
                assert angle < CAMERA_FIELD_OF_VIEW / 2


class SceneProbe:
    """Stands in for Meshcat: keeps the objects and transforms it is
    given."""

    def __init__(self):
        self.objects, self.transforms = {}, {}

    def SetObject(self, path, shape, rgba):
        self.objects[path] = shape

    def SetTransform(self, path, X, time=None):
        self.transforms[path] = X


def test_the_cylinders_are_drawn_between_their_pins():
    """N3_cylinder at 2 m: each cylinder's barrel starts at its ground pin
    G and its rod ends at its bar pin P, both along P - G, and |P - G| is
    the actuator's length l(theta) (the cylinder's closed form,
    ActuatorConfig.kinematics)."""
    from pydrake.systems.framework import DiagramBuilder

    from lift_drake.models.plant import AddLiftPlant
    from lift_drake.visualization import CYLINDER_PATH, CylinderDrawing

    params = load_scenario("N3_cylinder").lift
    lift = AddLiftPlant(DiagramBuilder(), params)
    context = lift.plant.CreateDefaultContext()
    lift.plant.SetPositions(context, lift.consistent_positions(2.0))
    probe = SceneProbe()
    drawing = CylinderDrawing(probe, lift)
    drawing.update(lift.plant, context)
    actuator = params.actuator
    length = actuator.kinematics(params, params.theta_of_height(2.0))[0]
    assert len(drawing.cylinders) == 2           # one per pantograph
    for k, (_, _, _, anchor) in enumerate(drawing.cylinders):
        barrel = probe.transforms[f"{CYLINDER_PATH}/{k}/barrel"]
        rod = probe.transforms[f"{CYLINDER_PATH}/{k}/rod"]
        axis = barrel.rotation().matrix()[:, 2]
        start = barrel.translation() - axis * actuator.closed_length / 2
        end = rod.translation() + axis * drawing.rod / 2
        # Kinematics to round-off: the pins' positions from the plant.
        assert np.allclose(start, anchor, atol=1e-12)
        assert np.linalg.norm(end - anchor) == pytest.approx(length,
                                                             abs=1e-9)
        assert np.allclose(rod.rotation().matrix()[:, 2], axis, atol=1e-12)
    # A roller lift has none.
    roller = AddLiftPlant(DiagramBuilder(), load_scenario("B1").lift)
    assert CylinderDrawing(SceneProbe(), roller).cylinders == []


def test_a_meshcat_freed_by_another_threads_collector_does_not_abort():
    """Drake aborts the process when a Meshcat is destroyed in another
    thread than its own, and the cycles that hold one are freed by the
    garbage collector in whichever thread runs it (once, Dask's event
    loop in a test worker). quiet_meshcat keeps each until its next call
    in its own thread. In a subprocess: without that, it aborts."""
    import subprocess
    import sys

    code = "\n".join([
        "import gc, threading",
        "from lift_drake.visualization import quiet_meshcat",
        "class Cycle: pass",
        "cycle = Cycle(); cycle.itself = cycle; cycle.meshcat = quiet_meshcat()",
        "del cycle",
        "collector = threading.Thread(target=gc.collect)",
        "collector.start(); collector.join()",
        "quiet_meshcat()   # frees the first, in this thread",
        "print('survived')",
    ])
    done = subprocess.run([sys.executable, "-c", code], capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-500:]
    assert done.stdout.strip() == "survived"
