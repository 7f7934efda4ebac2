"""The MJCF scene, generated from primitives: the iCub right arm and hand built link by
link from the DH tables of :mod:`.kinematics` (so MuJoCo's forward kinematics is iKin's),
the right-eye camera, a table, and one graspable object per grasp type.

Physics choices (../shared/docs/ICUB_ARM.md, "what held objects"): elliptic friction
cones, impratio 10, 4 noslip iterations, fingertip friction 1.5 with condim 6, gravity
compensation on the robot (the iCub's own controllers compensate gravity; it lets stiff
position servos track the commanded posture without a steady-state sag).

Collision groups (contype/conaffinity bits) keep two actors apart in one world: the robot
("self", bit 1) touches the table and its own objects; the demonstrator ("other", bit 2,
optional) touches the table and its own objects; no arm touches itself or the other arm.

Hand motors drive the first joint of each coupling group; the other joints of the group
follow through ``<equality joint>`` constraints with the iCubFinger factors.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import mujoco
import numpy as np

from ..body import JOINT_NAMES, N_ARM, N_JOINTS
from . import kinematics as kin

# --- the scene ------------------------------------------------------------------------
TABLE_TOP = -0.05  # table surface height in the root frame (m)
TIMESTEP = 0.002  # s per mj_step
# Gaze of the right eye: neck pitch, neck yaw, eye tilt (deg), chosen so that the
# workspace is near the image centre and the demonstrator at 180 deg is in view.
GAZE_DEG = dict(neck_pitch=-36.0, neck_yaw=-12.0, eye_tilt=-20.0)
IMAGE_W, IMAGE_H, FOVY_DEG = 320, 240, 56.0

# Objects: nominal sizes (m); randomised sizes are drawn in mns_ros.sim.tasks.
OBJECT_BODIES = {"power": "can", "side": "card", "precision": "ball"}
PARK_X = 0.6  # parking shelf for the objects not in use, behind the robot

# Collision bits.
SELF_BIT, OTHER_BIT = 2, 4
ROBOT_DENSITY = 1000.0

FINGER_RADIUS = {
    "thumb": 0.0075,
    "index": 0.0068,
    "middle": 0.0068,
    "ring": 0.0065,
    "little": 0.006,
}


@dataclass(frozen=True)
class Actor:
    prefix: str  # "" for the robot, "other_" for the demonstrator
    bit: int
    rgba: str


SELF = Actor("", SELF_BIT, "0.85 0.85 0.88 1")
OTHER = Actor("other_", OTHER_BIT, "0.55 0.7 0.95 1")


def _f(v) -> str:
    return " ".join(f"{x:.9g}" for x in np.ravel(v))


def _quat(R: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation matrix."""

    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, dtype=float).ravel())
    return q


def _pose(H: np.ndarray) -> str:
    return f'pos="{_f(H[:3, 3])}" quat="{_f(_quat(H[:3, :3]))}"'


def _rz(angle: float) -> np.ndarray:
    return kin.dh(0.0, 0.0, 0.0, angle)


def _link_tail(a: float, d: float, alpha: float) -> np.ndarray:
    return kin.dh(a, d, alpha, 0.0)


def eye_pose() -> np.ndarray:
    """(4, 4) right-eye frame in the root frame at the scene's gaze (z optical axis)."""
    g = {k: v * kin.DEG for k, v in GAZE_DEG.items()}
    q = np.array([0.0, 0.0, 0.0, g["neck_pitch"], 0.0, g["neck_yaw"], g["eye_tilt"], 0.0])
    return kin.chain(kin.H0_ROOT, kin.EYE_DH, q)[-1]


def camera_xml(name: str, H_eye: np.ndarray) -> str:
    """A MuJoCo camera at the eye frame: MuJoCo cameras look along -z with y up, the eye
    looks along z with y down, so R_cam = R_eye diag(1, -1, -1)."""
    R = H_eye[:3, :3] @ np.diag([1.0, -1.0, -1.0])
    H = np.eye(4)
    H[:3, :3], H[:3, 3] = R, H_eye[:3, 3]
    return f'<camera name="{name}" {_pose(H)} fovy="{FOVY_DEG}"/>'


# --- the arm --------------------------------------------------------------------------
def _capsule(p0, p1, r, cls, rgba, name=None) -> str:
    nm = f'name="{name}" ' if name else ""
    return (
        f'<geom {nm}class="{cls}" type="capsule" size="{r}" fromto="{_f(p0)} {_f(p1)}" '
        f'rgba="{rgba}"/>'
    )


def _arm_xml(actor: Actor) -> str:
    """Nested bodies of the 7 arm links, ending in the hand body (hand frame)."""
    p = actor.prefix
    radii = (0.0, 0.03, 0.028, 0.026, 0.024, 0.02, 0.02)
    out: list[str] = []
    close = 0
    for k, (a, d, _alpha, offset) in enumerate(kin.ARM_DH):
        if k == 0:
            H = kin.ARM_BASE @ _rz(offset)
        else:
            pa, pd, palpha, _ = kin.ARM_DH[k - 1]
            H = _link_tail(pa, pd, palpha) @ _rz(offset)
        lo, hi = kin.JOINT_RANGE[k]
        # The joint may sit anywhere on its axis; shoulder pitch is put at the shoulder
        # (frame 1) rather than inside the torso (frame 0), so its keypoint is the shoulder.
        jpos = (0.0, 0.0, d) if k == 0 else (0.0, 0.0, 0.0)
        out.append(f'<body name="{p}{JOINT_NAMES[k]}_link" {_pose(H)} gravcomp="1">')
        out.append(
            f'<joint name="{p}{JOINT_NAMES[k]}" class="arm" pos="{_f(jpos)}" '
            f'range="{lo:.9g} {hi:.9g}"/>'
        )
        cls = "arm_visual" if k in (0, 1) else f"{p}arm_col"
        out.append(
            f'<geom class="arm_visual" type="sphere" size="{max(radii[k], 0.025) + 0.004:.9g}" '
            f'pos="{_f(jpos)}" rgba="{actor.rgba}"/>'
        )
        if k > 0 and abs(d) > 1e-6:
            out.append(_capsule((0, 0, 0), (0, 0, d), radii[k], cls, actor.rgba))
        if abs(a) > 1e-6 and k < 6:
            out.append(_capsule((0, 0, d), (a, 0, d), radii[k], cls, actor.rgba))
        if k == 6:
            # wrist to hand frame: part of the palm, drawn by the palm box below
            pass
        close += 1
    a, d, alpha, _ = kin.ARM_DH[-1]
    out.append(f'<body name="{p}hand" {_pose(_link_tail(a, d, alpha))} gravcomp="1">')
    out.append(_hand_xml(actor))
    out.append("</body>")
    out.append("</body>" * close)
    return "\n".join(out)


def _hand_xml(actor: Actor) -> str:
    """Palm and five fingers in the hand frame (iCubFinger H0 and links). Fingers bend
    towards +z of the hand frame: the palm faces +z."""
    p = actor.prefix
    out = [
        f'<geom name="{p}palm" class="{p}hand_col" type="box" size="0.032 0.03 0.0095" '
        f'pos="-0.028 0 -0.0105" rgba="{actor.rgba}"/>',
        f'<site name="{p}palm_centre" pos="-0.02 0 0" size="0.004"/>',
    ]
    for finger in kin.FINGER_ORDER:
        spec = kin.FINGERS[finger]
        links, drive = spec["links"], spec["drive"]
        r = FINGER_RADIUS[finger]
        close = 0
        for k, (a, d, _alpha, offset) in enumerate(links):
            if k == 0:
                H = spec["H0"] @ _rz(offset)
            else:
                pa, pd, palpha, _ = links[k - 1]
                H = _link_tail(pa, pd, palpha) @ _rz(offset)
            out.append(f'<body name="{p}{finger}{k}" {_pose(H)} gravcomp="1">')
            motor, factor = drive[k]
            if motor is not None:
                lo, hi = kin.JOINT_RANGE[motor] * factor
                out.append(
                    f'<joint name="{p}{finger}_j{k}" class="finger" range="{lo:.9g} {hi:.9g}"/>'
                )
            last = k == len(links) - 1
            # Spread links lie inside the palm; only the phalanges collide.
            inside_palm = (finger != "thumb" and k == 0 and finger != "middle") or (
                finger == "thumb" and k < 1
            )
            if abs(a) > 1e-6 or abs(d) > 1e-6:
                cls = "hand_visual" if inside_palm else (f"{p}tip_col" if last else f"{p}hand_col")
                name = f"{p}{finger}_tip" if last else None
                out.append(_capsule((0, 0, 0), (a, 0, d), r, cls, actor.rgba, name=name))
            if last:
                out.append(f'<site name="{p}{finger}_tip" pos="{_f((a, 0, d))}" size="0.003"/>')
            close += 1
        out.append("</body>" * close)
    return "\n".join(out)


def _equalities(actor: Actor) -> str:
    """Couplings inside a finger group: joint = ratio * the group's driven joint."""
    p = actor.prefix
    groups: dict[int, list[tuple[str, float]]] = {}
    for finger in kin.FINGER_ORDER:
        for k, (motor, factor) in enumerate(kin.FINGERS[finger]["drive"]):
            if motor is not None:
                groups.setdefault(motor, []).append((f"{p}{finger}_j{k}", factor))
    out = []
    for joints in groups.values():
        (j0, f0), rest = joints[0], joints[1:]
        for j, f in rest:
            out.append(
                f'<joint joint1="{j}" joint2="{j0}" polycoef="0 {f / f0:.9g} 0 0 0" '
                f'solref="0.004 1" solimp="0.95 0.99 0.001"/>'
            )
    return "\n".join(out)


def driven_joint(actor_prefix: str, motor: int) -> str:
    """Name of the MuJoCo joint that a motor drives (the first joint of its group)."""
    if motor < N_ARM:
        return f"{actor_prefix}{JOINT_NAMES[motor]}"
    for finger in kin.FINGER_ORDER:
        for k, (m, _) in enumerate(kin.FINGERS[finger]["drive"]):
            if m == motor:
                return f"{actor_prefix}{finger}_j{k}"
    raise ValueError(f"motor {motor} drives no joint")


def motor_factor(motor: int) -> float:
    """Motor angle = joint angle / factor for the driven joint of a motor."""
    if motor < N_ARM:
        return 1.0
    for finger in kin.FINGER_ORDER:
        for m, f in kin.FINGERS[finger]["drive"]:
            if m == motor:
                return f
    raise ValueError(motor)


# Servo gains: stiff enough to settle within one control step; damping near critical for
# the joint's inertia at the home posture (shoulder ~0.067, elbow ~0.035, wrist ~0.021
# kg m^2 including armature).
ARM_KP = 300.0  # N m / rad
ARM_KV = (9.0, 9.0, 6.5, 6.5, 5.0, 5.0, 5.0)  # N m s / rad
HAND_KP, HAND_KV = 0.6, 0.02


def _actuators(actor: Actor) -> str:
    """One position servo per motor on its driven joint, in joint units (ctrl = motor
    angle x the group factor; mns_ros.sim.arm converts)."""
    out = []
    for m in range(N_JOINTS):
        joint = driven_joint(actor.prefix, m)
        lo, hi = kin.JOINT_RANGE[m] * motor_factor(m)
        kp, kv, force = (ARM_KP, ARM_KV[m], 40.0) if m < N_ARM else (HAND_KP, HAND_KV, 1.5)
        out.append(
            f'<position name="{actor.prefix}{JOINT_NAMES[m]}" joint="{joint}" '
            f'kp="{kp:.9g}" kv="{kv:.9g}" ctrlrange="{lo:.9g} {hi:.9g}" '
            f'forcerange="{-force:.9g} {force:.9g}"/>'
        )
    return "\n".join(out)


def _object_xml(actor: Actor, grasp: str, slot: int) -> str:
    """One free object parked on the shelf behind the robot; sizes are set at run time."""
    name = f"{actor.prefix}{OBJECT_BODIES[grasp]}"
    y = -0.2 + 0.15 * slot + (0.5 if actor is OTHER else 0.0)
    col = f'contype="{actor.bit}" conaffinity="{actor.bit}"'
    geom = {
        "power": 'type="cylinder" size="0.026 0.05" rgba="0.85 0.3 0.2 1" density="400"',
        "side": 'type="box" size="0.02 0.006 0.025" rgba="0.2 0.6 0.3 1" density="600"',
        "precision": 'type="sphere" size="0.015" rgba="0.25 0.35 0.85 1" density="800"',
    }[grasp]
    return (
        f'<body name="{name}" pos="{PARK_X} {y} {TABLE_TOP + 0.06}">'
        f'<freejoint name="{name}"/>'
        f'<geom name="{name}" {geom} {col} condim="6" friction="1.2 0.02 0.002" '
        f'solref="0.004 1"/></body>'
    )


def _actor_defaults(actor: Actor) -> str:
    p, b = actor.prefix, actor.bit
    return f"""
    <default class="{p}arm_col"><geom contype="{b}" conaffinity="0" condim="3" density="{ROBOT_DENSITY}"/></default>
    <default class="{p}hand_col"><geom contype="{b}" conaffinity="0" condim="4" friction="1.5 0.02 0.002" density="{ROBOT_DENSITY}"/></default>
    <default class="{p}tip_col"><geom contype="{b}" conaffinity="0" condim="6" friction="1.5 0.02 0.002" density="{ROBOT_DENSITY}"/></default>"""


def build_mjcf(demonstrator: bool = False) -> str:
    """The scene as an MJCF string. ``demonstrator`` adds the second arm (prefix
    ``other_``) under a mocap base, with its own set of objects."""
    actors = [SELF] + ([OTHER] if demonstrator else [])
    defaults = "".join(_actor_defaults(a) for a in actors)
    table_bits = SELF_BIT | OTHER_BIT
    parts = [
        f"""<mujoco model="icub_right_arm">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{TIMESTEP}" cone="elliptic" impratio="10" noslip_iterations="4"
          integrator="implicitfast" gravity="0 0 -9.81"/>
  <visual><global offwidth="640" offheight="480"/><quality shadowsize="0"/>
    <headlight ambient="0.4 0.4 0.4" diffuse="0.6 0.6 0.6"/></visual>
  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.55 0.65 0.8" rgb2="0.95 0.95 0.97" width="64" height="64"/>
    <texture name="floor" type="2d" builtin="checker" rgb1="0.35 0.35 0.38" rgb2="0.42 0.42 0.45" width="64" height="64"/>
    <material name="floor" texture="floor" texrepeat="12 12"/>
  </asset>
  <default>
    <joint type="hinge" axis="0 0 1" limited="true"/>
    <default class="arm"><joint damping="0.5" armature="0.02"/></default>
    <default class="finger"><joint damping="0.002" armature="0.0002"/></default>
    <default class="arm_visual"><geom contype="0" conaffinity="0" density="{ROBOT_DENSITY}"/></default>
    <default class="hand_visual"><geom contype="0" conaffinity="0" density="{ROBOT_DENSITY}"/></default>{defaults}
    <site rgba="1 0.8 0 1" group="4"/>
  </default>
  <worldbody>
    <geom name="table" type="box" size="0.35 0.45 0.02" pos="-0.3 0.12 {TABLE_TOP - 0.02}"
          contype="0" conaffinity="{table_bits}" condim="6" friction="1.0 0.02 0.002" rgba="0.62 0.5 0.38 1"/>
    <geom name="shelf" type="box" size="0.1 0.6 0.02" pos="{PARK_X} 0.1 {TABLE_TOP - 0.02}"
          contype="0" conaffinity="{table_bits}" rgba="0.4 0.4 0.4 1"/>
    <geom name="torso" type="box" size="0.06 0.09 0.12" pos="0.03 0 0.08" contype="0" conaffinity="0" rgba="0.8 0.8 0.82 1"/>
    <geom name="head" type="sphere" size="0.075" pos="-0.01 0 0.33" contype="0" conaffinity="0" rgba="0.9 0.9 0.92 0.3"/>
    {camera_xml("eye", eye_pose())}
    <camera name="overview" pos="-0.85 -0.2 0.4" xyaxes="0.482 -0.876 0 0.458 0.252 0.852" fovy="50"/>
    <geom name="floor" type="plane" size="3 3 0.1" pos="0 0 -0.75" material="floor" contype="0" conaffinity="0"/>
    <light pos="-0.3 0.2 1.2" dir="0 0 -1" diffuse="0.5 0.5 0.5"/>
"""
    ]
    parts.append(_arm_xml(SELF))
    if demonstrator:
        parts.append(
            '<body name="other_base" mocap="true" pos="0 0 0">'
            '<geom type="box" size="0.06 0.09 0.12" pos="0.03 0 0.08" contype="0" '
            f'conaffinity="0" rgba="{OTHER.rgba}"/>'
        )
        parts.append(_arm_xml(OTHER))
        parts.append("</body>")
    for actor in actors:
        for slot, grasp in enumerate(OBJECT_BODIES):
            parts.append(_object_xml(actor, grasp, slot))
    parts.append("</worldbody>\n<equality>")
    parts.extend(_equalities(a) for a in actors)
    parts.append("</equality>\n<actuator>")
    parts.extend(_actuators(a) for a in actors)
    parts.append("</actuator>\n</mujoco>")
    return "\n".join(parts)


@lru_cache(maxsize=4)
def mjcf(demonstrator: bool = False) -> str:
    return build_mjcf(demonstrator)


def load_model(demonstrator: bool = False):
    """A compiled ``mujoco.MjModel`` of the scene."""

    return mujoco.MjModel.from_xml_string(mjcf(demonstrator))
