"""One grasp in the MuJoCo scene, driven by the executive policy, with its success test
and (optionally) its record: motor sequence and keypoints, one row per control step."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..body import HOME, N_ARM
from ..sim import tasks
from ..sim.arm import ArmSim
from .executive import HI, LO, ExecutivePolicy, ObjectInfo

LIFT_MIN = 0.05  # m above the object's resting height
HOLD_MIN = 1.0  # s held at or above LIFT_MIN after the sequence ends
START_NOISE_DEG = 10.0  # start postures: home +- this per arm joint


def start_posture(rng: np.random.Generator) -> np.ndarray:
    """A start posture near home: each arm joint moved by up to START_NOISE_DEG."""
    q = HOME.copy()
    noise = np.radians(START_NOISE_DEG)
    q[:N_ARM] += rng.uniform(-noise, noise, N_ARM)
    return np.clip(q, LO, HI)


SIZE_DIMS = {"power": 2, "side": 3, "precision": 1}


@dataclass
class GraspRecord:
    grasp: str
    placement: tasks.Placement
    success: bool
    lifted: float  # height above rest at the end of the hold (m)
    held: float  # s at >= LIFT_MIN during the hold
    motor: np.ndarray  # (T, 16) measured joint angles after each step
    targets: np.ndarray  # (T, 16) commanded joint angles
    keypoints: np.ndarray  # (T, 20, 3) in the actor's root frame
    phases: list[str] = field(default_factory=list)


def object_info(sim: ArmSim, actor: str = "self") -> ObjectInfo:
    """The active object as the actor sees it (its own root frame)."""
    st = sim.object_state(actor)
    p, R = sim.object_in_actor_frame(actor)
    yaw = float(np.arctan2(R[1, 0], R[0, 0]))
    return ObjectInfo(st.grasp, p, st.size[: SIZE_DIMS[st.grasp]].copy(), yaw)


def to_actor_frame(sim: ArmSim, points: np.ndarray, actor: str) -> np.ndarray:
    H = sim.actor_frame(actor)
    return (points - H[:3, 3]) @ H[:3, :3]


def run_grasp(
    sim: ArmSim,
    policy: ExecutivePolicy,
    placement: tasks.Placement,
    actor: str = "self",
    start: np.ndarray | None = None,
    reset: bool = True,
    hold: float = HOLD_MIN,
    record: bool = True,
    on_step: Callable[[str, ArmSim], None] | None = None,
) -> GraspRecord:
    """Place the object, run the grasp sequence to its end, hold ``hold`` seconds, and
    judge it: lifted >= 5 cm and held >= 1 s (``hold`` >= HOLD_MIN) counts as success.
    ``on_step(phase, sim)`` is called after every control step of the sequence."""
    if reset:
        sim.reset(HOME if start is None else start)
    elif start is not None:
        sim.set_posture(start, actor)
    sim.place_object(placement.grasp, placement.xy, placement.size, placement.yaw, actor=actor)
    sim.step()  # let the object settle on the table
    rest = sim.object_state(actor).position[2]
    policy.begin(object_info(sim, actor), sim.joint_positions(actor))
    motor, targets, kps, phases = [], [], [], []
    while True:
        phase = policy.phase
        cmd = policy.step(sim.joint_positions(actor))
        if policy.done:
            break
        sim.set_targets(cmd, actor)
        sim.step()
        if on_step is not None:
            on_step(policy.phase, sim)
        if record:
            motor.append(sim.joint_positions(actor))
            targets.append(cmd)
            kps.append(to_actor_frame(sim, sim.keypoints(actor), actor))
        phases.append(policy.phase if policy.phase != "done" else phase)
    held = 0.0
    n_hold = int(np.ceil(hold / sim.control_dt - 1e-9))
    height = sim.object_state(actor).position[2] - rest
    for _ in range(n_hold):
        sim.step()
        height = sim.object_state(actor).position[2] - rest
        held = held + sim.control_dt if height >= LIFT_MIN else 0.0
    success = held >= HOLD_MIN - 1e-9
    empty = np.zeros((0, 16))
    return GraspRecord(
        placement.grasp,
        placement,
        bool(success),
        float(height),
        float(held),
        np.array(motor) if motor else empty,
        np.array(targets) if targets else empty,
        np.array(kps) if kps else np.zeros((0, 20, 3)),
        phases,
    )
