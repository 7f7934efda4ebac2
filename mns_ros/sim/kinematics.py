"""The iCub right arm, hand and right eye as standard Denavit-Hartenberg chains (iKin,
``iCubArm`` "right_v2", ``iCubFinger``, ``iCubEye`` "right_v2"; see
../shared/docs/ICUB_ARM.md), and a vectorised forward kinematics over a batch of postures.

One DH link: H = Rz(theta) Tz(D) Tx(A) Rx(alpha), theta = q + offset. Joint i turns about
the z axis of frame i-1. Frames are in the iCub root frame (x backward, y to the robot's
right, z up), which is also the MuJoCo world frame of the scene.

This module is the robot's own forward model: the MJCF arm in :mod:`.model` is generated
from the same tables (and a test checks MuJoCo against it), the reach policy computes its
hand pose from joint angles with it, and reach training rolls it out in batches.

The 16 motors (iCub right arm part, joints 0-15) and the joints of each finger chain:
hand_finger (7) spreads index, ring and little by 1/3 each; a distal motor bends its two
distal phalanges by 1/2 each; pinky (15) bends the six ring and little phalanges by 1/3.
"""

from __future__ import annotations

import numpy as np

from ..body import N_ARM, N_JOINTS

DEG = np.pi / 180.0


# Motor ranges in radians. Arm: iKin limits (right_v2); hand: the iCub simulator
# (Sim_right_arm.ini), in motor units (a distal motor spans both of its phalanges).
JOINT_RANGE = (
    np.array(
        [
            (-95.5, 5.0),
            (0.0, 160.8),
            (-37.0, 100.0),
            (5.5, 106.0),
            (-50.0, 50.0),
            (-65.0, 10.0),
            (-25.0, 25.0),
            (0.0, 60.0),
            (10.0, 90.0),
            (0.0, 90.0),
            (0.0, 90.0),
            (0.0, 90.0),
            (0.0, 90.0),
            (0.0, 90.0),
            (0.0, 90.0),
            (0.0, 115.0),
        ]
    )
    * DEG
)
# iKin's thumb opposition link is bounded 10..90 deg; the simulator file says 0..90. We
# keep iKin's lower bound: below 10 deg the thumb lies inside the palm box.

# Root -> DH frame 0 (iCubArm / iCubEye, version < 3).
H0_ROOT = np.array(
    [[0.0, -1.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0], [1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
)
# (A, D, alpha, offset), torso held at 0 as seen by the right arm.
TORSO_DH = (
    (0.032, 0.0, np.pi / 2, 0.0),
    (0.0, -0.0055, np.pi / 2, -np.pi / 2),
    (-0.0233647, -0.1433, np.pi / 2, -105.0 * DEG),
)
ARM_DH = (
    (0.0, -0.10774, np.pi / 2, -np.pi / 2),  # shoulder pitch
    (0.0, 0.0, -np.pi / 2, -np.pi / 2),  # shoulder roll
    (-0.015, -0.15228, -np.pi / 2, -105.0 * DEG),  # shoulder yaw
    (0.015, 0.0, np.pi / 2, 0.0),  # elbow
    (0.0, -0.1413, np.pi / 2, -np.pi / 2),  # wrist prosup
    (0.0, 0.0, np.pi / 2, np.pi / 2),  # wrist pitch
    (0.0625, 0.02598, 0.0, np.pi),  # wrist yaw -> hand frame
)
# Right eye: torso links 0-1 as above, then the neck base, neck pitch, roll, yaw, eye
# tilt, eye pan.
EYE_DH = (
    (0.032, 0.0, np.pi / 2, 0.0),
    (0.0, -0.0055, np.pi / 2, -np.pi / 2),
    (0.0, -0.2233, -np.pi / 2, -np.pi / 2),
    (0.0095, 0.0, np.pi / 2, np.pi / 2),  # neck pitch
    (0.0, 0.0, -np.pi / 2, -np.pi / 2),  # neck roll
    (-0.0509, 0.08205, -np.pi / 2, np.pi / 2),  # neck yaw
    (0.0, 0.034, -np.pi / 2, 0.0),  # eye tilt
    (0.0, 0.0, np.pi / 2, -np.pi / 2),  # eye pan
)


def _h(rows) -> np.ndarray:
    return np.array(rows + [[0.0, 0.0, 0.0, 1.0]])


# Finger chains of the right hand (iCubFinger): H0 relative to the hand frame, links
# (A, D, alpha, offset), and for each link the motor that drives it and the factor.
FINGERS = {
    "thumb": dict(
        H0=_h(
            [
                [0.478469, 0.063689, -0.875792, -0.024029759],
                [-0.878095, 0.039246, -0.476873, -0.01193433],
                [0.004, 0.997198, 0.074703, -0.00168926],
            ]
        ),
        links=(
            (0.0, 0.0, -np.pi / 2, 0.0),
            (0.0210, 0.0056, 0.0, 0.0),
            (0.0260, 0.0, 0.0, 0.0),
            (0.0220, 0.0, 0.0, 0.0),
            (0.0168, 0.0, -np.pi / 2, 0.0),
        ),
        drive=((8, 1.0), (None, 0.0), (9, 1.0), (10, 0.5), (10, 0.5)),
    ),
    "index": dict(
        H0=_h(
            [
                [0.898138, 0.439714, 0.0, 0.00245549],
                [-0.43804, 0.89472, 0.087156, -0.025320433],
                [0.038324, -0.078278, 0.996195, -0.010973325],
            ]
        ),
        links=(
            (0.0148, 0.0, np.pi / 2, 0.0),
            (0.0259, 0.0, 0.0, 0.0),
            (0.0220, 0.0, 0.0, 0.0),
            (0.0168, 0.0, -np.pi / 2, 0.0),
        ),
        drive=((7, 1 / 3), (11, 1.0), (12, 0.5), (12, 0.5)),
    ),
    "middle": dict(
        H0=_h([[1.0, 0.0, 0.0, 0.0178], [0.0, 0.0, -1.0, -0.00830233], [0.0, 1.0, 0.0, -0.0118]]),
        links=((0.0285, 0.0, 0.0, 0.0), (0.0240, 0.0, 0.0, 0.0), (0.0168, 0.0, -np.pi / 2, 0.0)),
        drive=((13, 1.0), (14, 0.5), (14, 0.5)),
    ),
    "ring": dict(
        H0=_h(
            [
                [0.9998, 0.0192, 0.0, 0.001569230],
                [0.0191, -0.9960, 0.0872, 0.007158757],
                [0.0017, -0.0871, -0.9962, -0.011458935],
            ]
        ),
        links=(
            (0.0148, 0.0, -np.pi / 2, -20.0 * DEG),
            (0.0259, 0.0, 0.0, 0.0),
            (0.0220, 0.0, 0.0, 0.0),
            (0.0168, 0.0, -np.pi / 2, 0.0),
        ),
        drive=((7, 1 / 3), (15, 1 / 3), (15, 1 / 3), (15, 1 / 3)),
    ),
    "little": dict(
        H0=_h(
            [
                [0.9998, 0.0192, 0.0, -0.00042147],
                [0.0191, -0.9960, 0.0872, 0.0232755],
                [0.0017, -0.0871, -0.9962, -0.00956329],
            ]
        ),
        links=(
            (0.0148, 0.0, -np.pi / 2, -20.0 * DEG),
            (0.0219, 0.0, 0.0, 0.0),
            (0.0190, 0.0, 0.0, 0.0),
            (0.0168, 0.0, -np.pi / 2, 0.0),
        ),
        drive=((7, 1 / 3), (15, 1 / 3), (15, 1 / 3), (15, 1 / 3)),
    ),
}
FINGER_ORDER = ("thumb", "index", "middle", "ring", "little")
# The four fingertips among the 20 keypoints (thesis 5.1.1: "four finger tips").
TIP_FINGERS = ("thumb", "index", "middle", "ring")
# For the hand motors, the keypoint is the anchor of the first chain joint each motor
# drives (in FINGER_ORDER): motor -> (finger, link index).
MOTOR_ANCHOR = {
    7: ("index", 0),
    8: ("thumb", 0),
    9: ("thumb", 2),
    10: ("thumb", 3),
    11: ("index", 1),
    12: ("index", 2),
    13: ("middle", 0),
    14: ("middle", 1),
    15: ("ring", 1),
}


def dh(a: float, d: float, alpha: float, theta: np.ndarray) -> np.ndarray:
    """Rz(theta) Tz(d) Tx(a) Rx(alpha) for a batch of theta (...,) -> (..., 4, 4)."""
    theta = np.asarray(theta, dtype=float)
    c, s = np.cos(theta), np.sin(theta)
    ca, sa = np.cos(alpha), np.sin(alpha)
    H = np.zeros(theta.shape + (4, 4))
    H[..., 0, 0], H[..., 0, 1], H[..., 0, 2], H[..., 0, 3] = c, -s * ca, s * sa, a * c
    H[..., 1, 0], H[..., 1, 1], H[..., 1, 2], H[..., 1, 3] = s, c * ca, -c * sa, a * s
    H[..., 2, 1], H[..., 2, 2], H[..., 2, 3] = sa, ca, d
    H[..., 3, 3] = 1.0
    return H


def chain(H0: np.ndarray, links, q: np.ndarray) -> np.ndarray:
    """Frames of a DH chain: (..., n+1, 4, 4), frame 0 = H0, frame k after link k.
    ``q`` (..., n) joint angles (offsets are added here)."""
    q = np.asarray(q, dtype=float)
    frames = [np.broadcast_to(H0, q.shape[:-1] + (4, 4))]
    for k, (a, d, alpha, offset) in enumerate(links):
        frames.append(frames[-1] @ dh(a, d, alpha, q[..., k] + offset))
    return np.stack(frames, axis=-3)


def _fixed(H0: np.ndarray, links) -> np.ndarray:
    return chain(H0, links, np.zeros(len(links)))[-1]


ARM_BASE = _fixed(H0_ROOT, TORSO_DH)  # root -> the frame whose z is the shoulder pitch axis


def arm_frames(q_arm: np.ndarray) -> np.ndarray:
    """(..., 8, 4, 4): the shoulder base frame, then the frame after each arm joint; the
    last is the hand (end-effector) frame. ``q_arm`` (..., 7) radians."""
    return chain(ARM_BASE, ARM_DH, q_arm)


def hand_pose(q_arm: np.ndarray) -> np.ndarray:
    """(..., 4, 4) hand frame in the root frame."""
    return arm_frames(q_arm)[..., -1, :, :]


def finger_joint_angles(q: np.ndarray, finger: str) -> np.ndarray:
    """Chain joint angles of one finger from the 16 motor angles (iCubFinger::getChainJoints)."""
    q = np.asarray(q, dtype=float)
    cols = [
        q[..., m] * f if m is not None else np.zeros(q.shape[:-1])
        for m, f in FINGERS[finger]["drive"]
    ]
    return np.stack(cols, axis=-1)


def finger_frames(q: np.ndarray, finger: str, H_hand: np.ndarray | None = None) -> np.ndarray:
    """(..., n+1, 4, 4) frames of one finger in the root frame (hand frame if H_hand is
    the identity). ``q`` (..., 16) motor angles."""
    q = np.asarray(q, dtype=float)
    if H_hand is None:
        H_hand = hand_pose(q[..., :N_ARM])
    spec = FINGERS[finger]
    local = chain(spec["H0"], spec["links"], finger_joint_angles(q, finger))
    return H_hand[..., None, :, :] @ local


def keypoints(q: np.ndarray) -> np.ndarray:
    """The 20 keypoints of thesis 5.1.1, (..., 20, 3) in the root frame: the 16 joint
    positions (the point each motor's first joint turns about) and 4 fingertips."""
    q = np.asarray(q, dtype=float)
    arm = arm_frames(q[..., :N_ARM])
    fingers = {f: finger_frames(q, f, arm[..., -1, :, :]) for f in FINGER_ORDER}
    # Joint k turns about the z axis of frame k-1 (its origin is the keypoint), except the
    # shoulder pitch, whose frame 0 lies inside the torso: its keypoint is the point of its
    # axis at the shoulder (frame 1, A = 0), as in the MJCF model.
    pts = [arm[..., 1, :3, 3]] + [arm[..., k, :3, 3] for k in range(1, N_ARM)]
    for motor in range(N_ARM, N_JOINTS):
        finger, link = MOTOR_ANCHOR[motor]
        pts.append(fingers[finger][..., link, :3, 3])
    for finger in TIP_FINGERS:
        pts.append(fingers[finger][..., -1, :3, 3])
    return np.stack(pts, axis=-2)


def eye_pose(neck_pitch: float, eye_tilt: float = 0.0) -> np.ndarray:
    """(4, 4) right-eye frame in the root frame (optical axis = z, x right, y down), with
    neck roll, yaw and eye pan at 0."""
    q = np.array([0.0, 0.0, 0.0, neck_pitch, 0.0, 0.0, eye_tilt, 0.0])
    return chain(H0_ROOT, EYE_DH, q)[-1]


def rotation_error(R: np.ndarray, R_target: np.ndarray) -> np.ndarray:
    """Rotation vector (..., 3) of R_target R^T (root frame): the turn that would bring R
    onto R_target. Its norm is the angle between them."""
    E = R_target @ np.swapaxes(R, -1, -2)
    w = np.stack(
        [E[..., 2, 1] - E[..., 1, 2], E[..., 0, 2] - E[..., 2, 0], E[..., 1, 0] - E[..., 0, 1]],
        axis=-1,
    )
    cos = np.clip((np.trace(E, axis1=-2, axis2=-1) - 1.0) / 2.0, -1.0, 1.0)
    angle = np.arccos(cos)
    sin = np.sin(angle)
    scale = np.where(sin > 1e-6, angle / np.maximum(2.0 * sin, 1e-12), 0.5)
    return w * scale[..., None]


def pose_error(
    q_arm: np.ndarray, point: np.ndarray, p_target: np.ndarray, R_target: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(position error (..., 3), rotation error (..., 3)) of the hand point ``point`` (in
    the hand frame) and the hand orientation against a target pose (root frame)."""
    H = hand_pose(q_arm)
    p = (H[..., :3, :3] @ point[..., :, None])[..., 0] + H[..., :3, 3]
    return p_target - p, rotation_error(H[..., :3, :3], R_target)


def solve_ik(
    point: np.ndarray,
    p_target: np.ndarray,
    R_target: np.ndarray,
    q0: np.ndarray,
    rot_weight: float = 0.1,
    iters: int = 200,
    damping: float = 1e-3,
) -> tuple[np.ndarray, np.ndarray]:
    """Damped least squares on the 7 arm joints, within their limits, for a batch of
    targets. Returns (q (..., 7), residual (..., 2): position m, angle rad). A reference
    solver for tests and for checking that task ranges are reachable; the robot itself
    reaches with its learned CACLA policy."""
    q = np.array(
        np.broadcast_to(q0, np.broadcast_shapes(np.shape(q0), np.shape(p_target)[:-1] + (N_ARM,))),
        dtype=float,
    )
    lo, hi = JOINT_RANGE[:N_ARM, 0], JOINT_RANGE[:N_ARM, 1]
    eps = 1e-6
    for _ in range(iters):
        ep, er = pose_error(q, point, p_target, R_target)
        e = np.concatenate([ep, rot_weight * er], axis=-1)
        J = np.empty(q.shape[:-1] + (6, N_ARM))
        for j in range(N_ARM):
            dq = np.zeros(N_ARM)
            dq[j] = eps
            ep2, er2 = pose_error(q + dq, point, p_target, R_target)
            J[..., j] = -(np.concatenate([ep2, rot_weight * er2], axis=-1) - e) / eps
        JT = np.swapaxes(J, -1, -2)
        step = JT @ np.linalg.solve(J @ JT + damping * np.eye(6), e[..., None])
        q = np.clip(q + step[..., 0], lo, hi)
    ep, er = pose_error(q, point, p_target, R_target)
    return q, np.stack([np.linalg.norm(ep, axis=-1), np.linalg.norm(er, axis=-1)], axis=-1)
