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
