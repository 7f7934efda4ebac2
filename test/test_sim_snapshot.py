"""`mns sim snapshot` pictures: eye and overview side by side (rendering only here)."""

import numpy as np
import pytest

from mns_ros.motor import executive as ex

pytestmark = pytest.mark.unit


def test_snapshot_writes_eye_and_overview(tmp_path):
    from PIL import Image

    from mns_ros.motor.snapshot import snapshot

    policy = ex.ExecutivePolicy(*ex.new_networks(2))
    out = tmp_path / "s.png"
    try:
        info = snapshot(policy, "precision", str(out), seed=1, width=160, height=120)
    except Exception as exc:
        if "GL" in str(exc) or "gl" in str(exc):
            pytest.skip(f"offscreen rendering unavailable: {exc}")
        raise
    img = np.asarray(Image.open(out))
    assert img.shape == (120, 320, 3)
    left, right = img[:, :160].astype(float), img[:, 160:].astype(float)
    assert left.std() > 5 and right.std() > 5 and np.abs(left - right).mean() > 5  # two views
    assert info["grasp"] == "precision" and info["steps"] > 10


def test_snapshot_cli_needs_png(tmp_path, mns):
    res = mns("sim", "snapshot", "--grasp", "power", "--out", str(tmp_path / "x.jpg"))
    assert res.returncode == 2 and "must be a .png file" in res.stderr
