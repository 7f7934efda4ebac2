"""Pictures of a grasp: the arm holding its object, seen from the right eye and from an
overview camera (and the demonstrator at a perspective, if asked)."""

from __future__ import annotations

import numpy as np
from PIL import Image, ImageDraw

from ..body import HOME
from ..sim import tasks
from ..sim.arm import ArmSim
from .episode import run_grasp


def grasp_and_hold(sim: ArmSim, policy, grasp: str, seed: int, actor: str = "self"):
    """Run one grasp of a seeded placement and stop while the object is held."""

    rng = np.random.default_rng(seed)
    placement = tasks.sample_placement(grasp, rng)
    return run_grasp(sim, policy, placement, actor=actor, hold=0.3)


def snapshot(
    policy,
    grasp: str,
    path: str,
    seed: int = 0,
    perspective: float | None = None,
    width: int = 480,
    height: int = 360,
) -> dict:
    """Write a PNG: eye view | overview. With ``perspective``, the demonstrator does the
    grasp at that perspective instead and the robot's arm rests at home."""

    if perspective is None:
        sim = ArmSim()
        rec = grasp_and_hold(sim, policy, grasp, seed)
        who = "robot"
    else:
        sim = ArmSim(demonstrator=True)
        sim.perspective = float(perspective)
        sim.reset(HOME)

        rng = np.random.default_rng(seed)
        rec = run_grasp(
            sim, policy, tasks.sample_placement(grasp, rng), actor="other", reset=False, hold=0.3
        )
        who = f"demonstrator at {perspective:g} deg"
    try:
        views = [sim.render(cam, width, height) for cam in ("eye", "overview")]
    finally:
        sim.close()
    img = Image.fromarray(np.concatenate(views, axis=1))
    draw = ImageDraw.Draw(img)
    held = "held" if rec.lifted >= 0.05 else "not held"
    label = f"{grasp} grasp, {who}: {held} ({rec.lifted * 100:.1f} cm up)"
    draw.text((8, 6), "right eye", fill=(255, 255, 255))
    draw.text((width + 8, 6), "overview", fill=(255, 255, 255))
    draw.text((8, height - 16), label, fill=(255, 255, 255))
    img.save(path)
    return dict(grasp=grasp, lifted=rec.lifted, steps=len(rec.motor), who=who)
