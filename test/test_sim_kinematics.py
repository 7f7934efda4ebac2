"""The MJCF arm against the iKin DH tables, the right-eye projection against a hand-computed
case and MuJoCo's own renderer, and the perspective rotation."""

import numpy as np
import pytest

from mns_ros.data.dataset import to_unit
from mns_ros.sim import kinematics as kin
from mns_ros.sim import model as mdl
from mns_ros.sim.arm import ArmSim
from mns_ros.sim.camera import PinholeCamera, retina_range, rotate_about_workspace
from mns_ros.sim.tasks import WORKSPACE_CENTRE

pytestmark = pytest.mark.unit


@pytest.fixture(scope="module")
def sim():
    s = ArmSim()
    yield s
    s.close()


def dh_reference(q):
    """Independent DH product for the arm: root -> H0 -> torso at 0 -> 7 links."""

    def link(a, d, alpha, theta):
        ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
        return np.array(
            [
                [ct, -st * ca, st * sa, a * ct],
                [st, ct * ca, -ct * sa, a * st],
                [0, sa, ca, d],
                [0, 0, 0, 1],
            ]
        )

    H = kin.H0_ROOT.copy()
    for a, d, alpha, off in kin.TORSO_DH:
        H = H @ link(a, d, alpha, off)
    frames = [H]
    for (a, d, alpha, off), qi in zip(kin.ARM_DH, q[:7]):
        H = H @ link(a, d, alpha, qi + off)
        frames.append(H)
    return frames


def test_forward_kinematics_matches_dh_table_at_random_poses(sim):
    rng = np.random.default_rng(0)
    for _ in range(20):
        q = rng.uniform(kin.JOINT_RANGE[:, 0], kin.JOINT_RANGE[:, 1])
        sim.set_posture(q)
        ref = dh_reference(q)
        hand = sim.model.body("hand").id
        np.testing.assert_allclose(sim.data.xpos[hand], ref[-1][:3, 3], atol=1e-9)
        np.testing.assert_allclose(sim.data.xmat[hand].reshape(3, 3), ref[-1][:3, :3], atol=1e-8)
        # all 20 keypoints (fingers through iCubFinger's H0, rounded to 6 digits in iKin)
        np.testing.assert_allclose(sim.keypoints(), kin.keypoints(q), atol=5e-6)
        np.testing.assert_allclose(sim.joint_positions(), q, atol=1e-9)


def test_zero_posture_is_the_documented_hanging_arm():
    f = kin.arm_frames(np.zeros(7))
    np.testing.assert_allclose(f[1, :3, 3], [-0.0108, 0.1101, 0.1753], atol=2e-4)  # shoulder
    assert f[-1, 2, 3] < f[1, 2, 3] - 0.25  # hand below


def test_finger_couplings_follow_the_motor(sim):
    q = np.zeros(16)
    q[:7] = np.radians([-30, 40, 20, 70, 0, -20, 0])
    q[12] = np.radians(80)  # index distal: two phalanges at 40 deg each
    q[15] = np.radians(90)  # pinky: six phalanges at 30 deg each
    sim.reset(q)
    sim.set_targets(q)
    sim.step(5)
    m, d = sim.model, sim.data
    j = lambda name: d.qpos[m.jnt_qposadr[m.joint(name).id]]
    assert j("index_j2") == pytest.approx(np.radians(40), abs=0.02)
    assert j("index_j3") == pytest.approx(j("index_j2"), abs=0.01)
    for name in ("ring_j1", "ring_j2", "ring_j3", "little_j1", "little_j2", "little_j3"):
        assert j(name) == pytest.approx(np.radians(30), abs=0.02)


def test_projection_hand_computed_case():
    cam = PinholeCamera(np.zeros(3), np.eye(3), fovy_deg=90.0, width=200, height=100)
    # f = (100 / 2) / tan(45 deg) = 50; a point 1 m in front (MuJoCo cameras look along -z)
    np.testing.assert_allclose(cam.project([0.1, 0.2, -1.0]), [105.0, 40.0])
    np.testing.assert_allclose(cam.project([-0.2, -0.1, -2.0]), [95.0, 52.5])
    with pytest.raises(ValueError, match="behind the eye"):
        cam.project([0.0, 0.0, 1.0])


def test_eye_camera_is_mujocos_camera(sim):
    a, b = PinholeCamera.eye(), PinholeCamera.from_mujoco(sim.model, sim.data)
    np.testing.assert_allclose(a.position, b.position, atol=1e-9)
    np.testing.assert_allclose(a.rotation, b.rotation, atol=1e-8)
    assert b.fovy_deg == pytest.approx(mdl.FOVY_DEG)


def test_projection_matches_a_rendered_marker(sim):
    sim.reset()
    sim.place_object("precision", (-0.26, 0.10), (0.015,))
    try:
        img = sim.render("eye")
    except Exception as exc:
        pytest.skip(f"offscreen rendering unavailable: {exc}")
    blue = (img[..., 2] > 150) & (img[..., 0] < 120) & (img[..., 1] < 150)
    ys, xs = np.nonzero(blue)
    assert len(xs) > 50
    uv = PinholeCamera.eye().project(sim.object_state().position)
    # pixel centres sit at +0.5; the ball's silhouette centroid is its centre's image
    assert abs(xs.mean() + 0.5 - uv[0]) < 1.0 and abs(ys.mean() + 0.5 - uv[1]) < 1.0


def test_perspective_rotation_about_the_workspace_axis():
    c = np.array([*WORKSPACE_CENTRE, 0.3])
    p = c + np.array([0.1, 0.0, -0.2])
    np.testing.assert_allclose(rotate_about_workspace(c, 90), c)  # on the axis
    np.testing.assert_allclose(rotate_about_workspace(p, 180), c + [-0.1, 0.0, -0.2], atol=1e-12)
    np.testing.assert_allclose(rotate_about_workspace(p, 90), c + [0.0, 0.1, -0.2], atol=1e-12)
    q = p
    for _ in range(4):
        q = rotate_about_workspace(q, 90)
    np.testing.assert_allclose(q, p, atol=1e-12)


def test_retina_rescaling_is_fixed_and_bounded():
    rng = np.random.default_rng(0)
    px = rng.uniform(0, 300, (50, 40))
    rr = retina_range(px)
    v = to_unit(px, rr)
    assert v.min() >= -1 and v.max() <= 1 and v.min() < -0.8 and v.max() > 0.8
    assert (to_unit(px + 1000, rr) == 1.0).all()  # out of range clips, never grows
    assert v.dtype == np.float32  # as a dataset stores it
