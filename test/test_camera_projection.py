"""The camera node's projection (pure functions of mns_ros.nodes.camera): a self grasp's
keypoints come out as the dataset's rows were made."""

from __future__ import annotations

import numpy as np
import pytest

pytestmark = pytest.mark.unit


def test_camera_projects_as_the_dataset_was_made(graph_run):
    """A self grasp's keypoints through the camera node's projection equal the run's
    dataset rows made from the same trajectory (thesis rotation method, same eye, same
    rescaling) - so the live STSp sees what it was trained on."""
    from mns_ros.data.dataset import to_unit
    from mns_ros.nodes.camera import eye_of, retina_views
    from mns_ros.pipeline.generate import perspective_pixels
    from mns_ros.sim import camera as cam

    ds = graph_run.dataset()
    enc = graph_run.encoding()
    eye, axis, _ = eye_of(ds.meta)
    rng = np.random.default_rng(0)
    points = np.array([-0.25, 0.1, 0.05]) + rng.normal(0, 0.05, (20, 3))  # arm-like points in view
    views = retina_views(eye, axis, enc, points, 0, 0)
    expected = to_unit(perspective_pixels(points[None], cam.PinholeCamera.eye()), ds.retina_range)[
        :, 0
    ]
    assert [p for p, _ in views] == [0, 90, 180, 270]
    assert np.array_equal(
        np.array([r for _, r in views]), expected
    )  # the very numbers of a dataset row
    # the demonstrator standing at 90 deg shows what the 90 deg rotation of the robot shows
    other = retina_views(eye, axis, enc, cam.rotate_about_workspace(points, 90), 1, 90)
    assert other[0][0] == 90 and np.allclose(other[0][1], expected[1], atol=1e-12)
