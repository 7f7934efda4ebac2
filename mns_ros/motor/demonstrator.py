"""The demonstrator ("other agent"), beyond the thesis: a second copy of the arm whose base
is turned by the perspective angle about the vertical axis through the workspace, acting
in the same MuJoCo world (collisions with the robot's arm and objects are off).

How it moves: it runs the robot's own trained executive policy in its own root frame --
joint angles in, joint targets out, its object's pose expressed in its frame -- on an
object placed at the same spot *of its own frame*. Gravity is vertical and the turn is
about a vertical axis, so its physics is the robot's physics turned; its keypoints are
the robot's keypoints turned by the perspective, which is exactly how the thesis made
the other perspectives (turn the self trajectory, then project). ``compare_with_rotation``
measures how well the two agree (differences come only from floating point and the
joint solver seeing two bodies at once).
"""

from __future__ import annotations

import numpy as np

from ..body import HOME
from ..sim import camera as cam
from ..sim.arm import ArmSim
from .episode import run_grasp


def demonstrate(sim: ArmSim, policy, placement, perspective: float, start=None):
    """The demonstrator grasps ``placement`` (in its own frame) at ``perspective`` while
    the robot rests at home; returns its GraspRecord and its keypoints in the world."""

    sim.perspective = float(perspective)
    sim.reset(HOME)
    world = []
    rec = run_grasp(
        sim,
        policy,
        placement,
        actor="other",
        reset=False,
        start=start,
        on_step=lambda phase, s: world.append(s.keypoints("other")),
    )
    return rec, np.array(world)


def compare_with_rotation(policy, placement, perspectives=(0, 90, 180, 270), start=None) -> dict:
    """Grasp ``placement`` as the robot, then as the demonstrator at each perspective;
    return the largest keypoint difference (m) and retina difference (pixels) between
    the demonstrator's view and the thesis's turned-and-projected self trajectory."""

    sim = ArmSim(demonstrator=True)
    eye = cam.PinholeCamera.eye()
    sim.perspective = 0.0
    sim.reset(HOME)
    mine = []
    run_grasp(
        sim,
        policy,
        placement,
        actor="self",
        reset=False,
        start=start,
        on_step=lambda phase, s: mine.append(s.keypoints("self")),
    )
    mine = np.array(mine)
    out = {}
    for p in perspectives:
        _, theirs = demonstrate(sim, policy, placement, p, start=start)
        n = min(len(mine), len(theirs))
        turned = cam.rotate_about_workspace(mine[:n], p)
        out[p] = dict(
            steps_self=len(mine),
            steps_other=len(theirs),
            keypoint_m=float(np.abs(theirs[:n] - turned).max()),
            retina_px=float(np.abs(eye.retina(theirs[:n]) - eye.retina(turned)).max()),
        )
    sim.close()
    return out
