"""Grasp tasks: where objects go, how big they are, and where the hand must be to grasp
them (the "affordance" of each grasp type, designed here, not learned).

Ranges (root frame, metres; the table top is at z = model.TABLE_TOP):
- object centre x in WORKSPACE_X (forward is -x), y in WORKSPACE_Y (right is +y);
- power: a can, radius 2.3-2.9 cm, height 9-11 cm;
- side: a standing card, 3.4-4.4 x 1.0-1.4 x 4.4-5.6 cm (width x thickness x height);
- precision: a ball, radius 1.3-1.7 cm.

The hand target of a grasp is a point of the hand frame (where the object's centre sits
in a good grasp) and an orientation of the hand frame (palm faces +z, fingers along +x,
thumb on the -y side): power from the side with the thumb up, side and precision from
above with the palm down. The heading of the fingers about the vertical, psi (0 = fingers
forward, + = turned to the right), is a linear function of the object position fitted
to where the arm reaches comfortably from its home posture (heading_fit.py-style scan
with relaxed yaw, kept in HEADING); the card stands turned so that its faces meet the
side of the index finger at that heading.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..body import GRASPS, grasp_index
from .model import TABLE_TOP

WORKSPACE_X = (-0.30, -0.24)
WORKSPACE_Y = (0.06, 0.16)
WORKSPACE_CENTRE = (
    0.5 * (WORKSPACE_X[0] + WORKSPACE_X[1]),
    0.5 * (WORKSPACE_Y[0] + WORKSPACE_Y[1]),
)

# Size ranges per grasp type, in the MuJoCo geom convention (half sizes, radius).
SIZE_RANGES = {
    "power": ((0.023, 0.029), (0.045, 0.055)),  # radius, half height
    "side": ((0.017, 0.022), (0.005, 0.007), (0.022, 0.028)),  # half width, thickness, height
    "precision": ((0.013, 0.017),),  # radius
}
# psi = c0 + c1 x + c2 y (rad), fitted over the workspace.
HEADING = {
    "power": (-1.805, -6.684, 3.137),
    "side": (-2.182, -5.937, 2.508),
    "precision": (-2.283, -5.421, 2.370),
}
# The card's face normal in the hand frame at a side grasp: the index finger's lateral axis.
CARD_NORMAL_HAND = np.array([-0.44, -0.89, 0.0]) / np.hypot(0.44, 0.89)

APPROACH = {"power": 0.06, "side": 0.06, "precision": 0.06}  # pre-grasp: the hand this far
# back along its palm normal (m)
LIFT = 0.08  # lift target: this far above the grasp pose (m)

# Hand postures (9 hand motors, degrees: hand_finger, thumb oppose, prox, distal, index
# prox, distal, middle prox, distal, pinky) the hand opens into while reaching: the
# grasp type's pre-shape, chosen so that no part of the hand meets the table or the
# object on the way in. The grasp network closes the hand from here.
PRESHAPE_DEG = {
    "power": (0, 10, 85, 0, 0, 0, 0, 0, 0),  # thumb along the index, clear of the can
    "side": (0, 12, 0, 0, 20, 0, 0, 0, 0),
    "precision": (0, 59, 40, 70, 10, 0, 10, 0, 0),
}
# A hand-designed closure per grasp type. Not used by the robot (its closure is learned);
# tests use it to show the scene can hold each object at all.
REFERENCE_CLOSURE_DEG = {
    "power": (0, 10, 85, 60, 90, 90, 90, 90, 115),
    "side": (0, 12, 35, 20, 23, 0, 0, 0, 0),
    "precision": (0, 59, 40, 90, 63, 16, 58, 15, 0),
}


@dataclass(frozen=True)
class Placement:
    """One grasp instance's object: type, centre (x, y) on the table, size, heading."""

    grasp: str
    xy: tuple[float, float]
    size: tuple[float, ...]
    yaw: float

    @property
    def height(self) -> float:
        """Centre height above the table."""
        return {
            "power": self.size[1] if len(self.size) > 1 else 0.0,
            "side": self.size[-1],
            "precision": self.size[0],
        }[self.grasp]

    @property
    def position(self) -> np.ndarray:
        return np.array([self.xy[0], self.xy[1], TABLE_TOP + self.height])


def _rz(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def hand_orientation(grasp: str, psi: float) -> np.ndarray:
    """(3, 3) target hand frame (columns x, y, z in the root frame) at heading psi."""
    if grasp == "power":
        R0 = np.array([[-1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, -1.0, 0.0]]).T  # thumb up
    else:
        R0 = np.array([[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]).T  # palm down
    return _rz(-psi) @ R0


def natural_heading(grasp: str, x: float, y: float) -> float:
    c0, c1, c2 = HEADING[grasp]
    return c0 + c1 * x + c2 * y


def card_yaw_for_heading(psi: float) -> float:
    """Card heading whose faces meet the index side of a palm-down hand at heading psi."""
    n = hand_orientation("side", psi) @ CARD_NORMAL_HAND
    return float(np.arctan2(-n[0], n[1]))  # the card's local y axis is its face normal


def heading_for_card(card_yaw: float, x: float, y: float) -> float:
    """Inverse of :func:`card_yaw_for_heading` (a card looks the same turned by pi): the
    solution nearest the natural heading at (x, y)."""
    base = card_yaw_for_heading(0.0)
    psi0 = natural_heading("side", x, y)
    psi = base - card_yaw
    return float(psi + np.pi * np.round((psi0 - psi) / np.pi))


def sample_placement(
    grasp: str, rng: np.random.Generator, yaw_jitter: float = np.radians(5)
) -> Placement:
    """A random instance of ``grasp`` within the stated ranges."""
    grasp_index(grasp)
    x = rng.uniform(*WORKSPACE_X)
    y = rng.uniform(*WORKSPACE_Y)
    size = tuple(float(rng.uniform(lo, hi)) for lo, hi in SIZE_RANGES[grasp])
    if grasp == "side":
        yaw = card_yaw_for_heading(natural_heading(grasp, x, y)) + rng.uniform(
            -yaw_jitter, yaw_jitter
        )
    else:
        yaw = rng.uniform(-np.pi, np.pi)  # can and ball look the same at any heading
    return Placement(grasp, (float(x), float(y)), size, float(yaw))


def grasp_point(grasp: str, size) -> np.ndarray:
    """Where the object's centre sits in the hand frame when grasped (m)."""
    size = np.asarray(size, dtype=float)
    if grasp == "power":
        # palm against the can at its centre height, the thumb along the index above it
        return np.array([-0.015, 0.0, size[0] + 0.004])
    if grasp == "precision":
        # the fingertips meet a little above the ball's equator, clear of the table
        return np.array([0.046, -0.021, 0.050 + (size[0] - 0.015)])
    # side: the face 6 mm off the side of the index finger (the thumb presses it there),
    # the top edge 0.3 cm below the palm
    return (
        np.array([0.045, -0.055, 0.022])
        + CARD_NORMAL_HAND * 0.006
        - CARD_NORMAL_HAND * (size[1] - 0.006)
        + np.array([0.0, 0.0, size[2] - 0.025])
    )


@dataclass(frozen=True)
class HandTarget:
    point: np.ndarray  # (3,) hand-frame point that must reach ``position``
    position: np.ndarray  # (3,) root frame
    rotation: np.ndarray  # (3, 3) hand frame orientation, root frame


def grasp_targets(grasp: str, position, size, yaw: float) -> dict[str, HandTarget]:
    """The three hand targets of a grasp sequence for an object at ``position`` (centre,
    root frame) of ``size`` and heading ``yaw``: pre-grasp, grasp, lift."""
    position = np.asarray(position, dtype=float)
    if grasp == "side":
        psi = heading_for_card(yaw, position[0], position[1])
    else:
        psi = natural_heading(grasp, position[0], position[1])
    R = hand_orientation(grasp, psi)
    point = grasp_point(grasp, size)
    normal = R[:, 2]
    return {
        "pregrasp": HandTarget(point, position - APPROACH[grasp] * normal, R),
        "grasp": HandTarget(point, position, R),
        "lift": HandTarget(point, position + np.array([0.0, 0.0, LIFT]), R),
    }


def preshape(grasp: str) -> np.ndarray:
    return np.radians(np.asarray(PRESHAPE_DEG[grasp], dtype=float))


__all__ = [
    "GRASPS",
    "Placement",
    "HandTarget",
    "sample_placement",
    "grasp_targets",
    "grasp_point",
    "hand_orientation",
    "preshape",
    "WORKSPACE_CENTRE",
    "SIZE_RANGES",
]
