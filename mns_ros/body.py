"""The body's vocabulary, the bottom layer every other part imports: the grasp types, the
perspectives the robot sees a grasp from, the actors, the 16 motors of the iCub right
arm and hand, and the home posture. Pure Python and numpy; nothing here knows of ROS,
MuJoCo or the learning rules.

The orders are the wire format: ``GRASPS[i]`` is ``mns_msgs`` ``GRASP_*`` = i, ``ACTORS[i]``
is ``ACTOR_*`` = i, and ``JOINT_NAMES`` is the order of every joint vector (datasets,
``/joint_states``, model inputs)."""

from __future__ import annotations

import numpy as np

__all__ = [
    "ACTORS",
    "GRASPS",
    "HOME",
    "HOME_DEG",
    "JOINT_NAMES",
    "N_ARM",
    "N_JOINTS",
    "N_POINTS",
    "N_RETINA",
    "PERSPECTIVES",
    "actor_index",
    "grasp_index",
    "perspective_index",
]

# Thesis Fig. 5.2: whole hand around a can, thumb pad against the index side of a card,
# thumb, index and middle tips on a small ball.
GRASPS = ("power", "side", "precision")

# Degrees about the vertical axis through the workspace (thesis 5.1.1): 0 is the robot's
# own view of its own arm (self-observation).
PERSPECTIVES = (0, 90, 180, 270)

# Who performs a grasp: the robot, or the demonstrator (another agent the robot watches).
ACTORS = ("self", "other")

# The iCub right arm part, joints 0-15 (icub-tech-iit documentation, icub-joints.md).
JOINT_NAMES = (
    "shoulder_pitch",
    "shoulder_roll",
    "shoulder_yaw",
    "elbow",
    "wrist_prosup",
    "wrist_pitch",
    "wrist_yaw",
    "hand_finger",
    "thumb_oppose",
    "thumb_proximal",
    "thumb_distal",
    "index_proximal",
    "index_distal",
    "middle_proximal",
    "middle_distal",
    "pinky",
)
N_JOINTS = len(JOINT_NAMES)
N_ARM = 7  # shoulder to wrist; the other nine move the hand

# Thesis 5.1.1: 16 arm joint positions and 4 fingertips, projected onto the right eye.
N_POINTS = 20
N_RETINA = 2 * N_POINTS

# The starting posture ("home"): the hand 14 cm above the table to the right of the
# workspace (root (-0.21, 0.27, 0.09)), so that reaching paths come from the side and from
# above instead of sweeping through the objects.
HOME_DEG = (5.0, 31.0, -37.0, 86.0, 2.0, 10.0, -16.0, 0, 10, 0, 0, 0, 0, 0, 0, 0)
HOME = np.radians(np.asarray(HOME_DEG, dtype=float))
HOME.setflags(write=False)


def _index(kind: str, value, names: tuple) -> int:
    try:
        return names.index(value)
    except ValueError:
        allowed = ", ".join(map(str, names))
        raise ValueError(f"unknown {kind} {value!r}; expected one of {allowed}") from None


def grasp_index(name: str) -> int:
    """Index of a grasp name; ValueError naming the allowed ones otherwise."""
    return _index("grasp", name, GRASPS)


def actor_index(name: str) -> int:
    """Index of an actor name ("self" or "other"); ValueError otherwise."""
    return _index("actor", name, ACTORS)


def perspective_index(degrees: int) -> int:
    """Index of a perspective in degrees (0, 90, 180, 270); ValueError otherwise."""
    return _index("perspective", degrees, PERSPECTIVES)
