"""``ArmSim``: the scene in MuJoCo, headless, behind a small Python API (no ROS here; the
``arm_sim`` node is a thin adapter over this).

One control step = ``substeps`` calls of ``mj_step`` (default 40 x 2 ms = 80 ms) with the
16 motor targets held. Motor angles follow the iCub convention (a distal motor's angle is
the sum of its two phalanges, pinky the sum of three, hand_finger three times the spread);
MuJoCo's servos act on the first joint of each group, in joint units, and the conversion
is a fixed vector of factors.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from ..body import JOINT_NAMES, N_ARM, N_JOINTS, grasp_index
from . import kinematics as kin
from . import model as mdl
from .tasks import WORKSPACE_CENTRE

ACTORS = ("self", "other")


@dataclass
class ObjectState:
    grasp: str
    position: np.ndarray  # (3,) m, centre, world (root) frame
    quat: np.ndarray  # (4,) w x y z
    size: np.ndarray  # geom size as MuJoCo holds it (m)


class _ActorIds:
    """Precomputed index arrays of one arm in the model (reading by name costs ~10x)."""

    def __init__(self, m, prefix: str):

        self.prefix = prefix
        J = mujoco.mjtObj.mjOBJ_JOINT
        self.driven = np.array(
            [mujoco.mj_name2id(m, J, mdl.driven_joint(prefix, k)) for k in range(N_JOINTS)]
        )
        self.driven_qpos = m.jnt_qposadr[self.driven]
        self.driven_dof = m.jnt_dofadr[self.driven]
        self.factor = np.array([mdl.motor_factor(k) for k in range(N_JOINTS)])
        self.actuators = np.array(
            [
                mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, f"{prefix}{n}")
                for n in JOINT_NAMES
            ]
        )
        self.tips = np.array(
            [
                mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"{prefix}{f}_tip")
                for f in kin.TIP_FINGERS
            ]
        )
        # every robot joint with (qpos address, dof address, motor, factor): to set a
        # posture by hand
        rows = [(int(self.driven[k]), k, 1.0) for k in range(N_ARM)]
        for finger in kin.FINGER_ORDER:
            for j, (motor, f) in enumerate(kin.FINGERS[finger]["drive"]):
                if motor is not None:
                    rows.append((mujoco.mj_name2id(m, J, f"{prefix}{finger}_j{j}"), motor, f))
        jids = np.array([r[0] for r in rows])
        self.all_qpos = m.jnt_qposadr[jids]
        self.all_dof = m.jnt_dofadr[jids]
        self.all_motor = np.array([r[1] for r in rows])
        self.all_factor = np.array([r[2] for r in rows])
        # hand part of each geom: 0 thumb, 1 index, 2 middle, 3 ring or little, 4 palm
        self.geom_part = np.full(m.ngeom, -1, dtype=int)
        parts = {"thumb": 0, "index": 1, "middle": 2, "ring": 3, "little": 3}
        for g in range(m.ngeom):
            body = m.body(int(m.geom_bodyid[g])).name
            if not body.startswith(prefix) or (not prefix and body.startswith("other_")):
                continue
            rest = body[len(prefix) :]
            if rest == "hand":
                self.geom_part[g] = 4
            for finger, k in parts.items():
                if rest.startswith(finger) and rest[len(finger) :].isdigit():
                    self.geom_part[g] = k
        self.objects = {}
        for grasp, body in mdl.OBJECT_BODIES.items():
            bid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"{prefix}{body}")
            jid = m.body_jntadr[bid]
            self.objects[grasp] = dict(
                body=bid,
                geom=int(m.body_geomadr[bid]),
                qpos=int(m.jnt_qposadr[jid]),
                dof=int(m.jnt_dofadr[jid]),
            )


class ArmSim:
    """The robot's right arm, table and objects (and optionally the demonstrator arm).

    Headless: no renderer exists until :meth:`render` is called."""

    def __init__(self, demonstrator: bool = False, substeps: int = 40):

        if substeps < 1:
            raise ValueError(f"substeps must be >= 1, got {substeps}")
        self._mj = mujoco
        self.model = mdl.load_model(demonstrator)
        self.data = mujoco.MjData(self.model)
        self.substeps = int(substeps)
        self.demonstrator = demonstrator
        self.ids = {"self": _ActorIds(self.model, "")}
        if demonstrator:
            self.ids["other"] = _ActorIds(self.model, "other_")
            self._other_mocap = self.model.body_mocapid[self.model.body("other_base").id]
        self._nominal = {
            g: self.model.geom_size[ids["geom"]].copy()
            for g, ids in self.ids["self"].objects.items()
        }
        self._density = {
            g: self.model.body_mass[ids["body"]] / self._volume(g, self._nominal[g])
            for g, ids in self.ids["self"].objects.items()
        }
        self._park = {
            a: {
                g: self.data.qpos[ids["qpos"] : ids["qpos"] + 7].copy()
                for g, ids in self.ids[a].objects.items()
            }
            for a in self.ids
        }
        self._renderers: dict[tuple[int, int], object] = {}
        self.active: dict[str, str | None] = {a: None for a in self.ids}
        self.perspective = 0.0
        self.steps = 0
        self.reset()

    # --- time ---------------------------------------------------------------------------
    @property
    def time(self) -> float:
        """Simulated time (s) since the last reset."""
        return float(self.data.time)

    @property
    def control_dt(self) -> float:
        return self.substeps * float(self.model.opt.timestep)

    # --- state --------------------------------------------------------------------------
    @property
    def joint_names(self) -> tuple[str, ...]:
        return JOINT_NAMES

    def reset(self, q: np.ndarray | None = None, actor: str = "self") -> None:
        """Everything back to the compiled state; the arm(s) at posture ``q`` (16 motor
        angles; default: all motors at their lower bound clipped to 0), objects parked."""
        self._mj.mj_resetData(self.model, self.data)
        self.steps = 0
        for a in self.ids:
            for g in self.ids[a].objects:
                self._park_object(a, g)
            self.active[a] = None
        if self.demonstrator:
            self.set_perspective(self.perspective)
        q0 = np.clip(np.zeros(N_JOINTS), kin.JOINT_RANGE[:, 0], kin.JOINT_RANGE[:, 1])
        for a in self.ids:
            self.set_posture(q0 if q is None else q, a)
        self._mj.mj_forward(self.model, self.data)

    def set_posture(self, q: np.ndarray, actor: str = "self") -> None:
        """Put an arm at motor angles ``q`` (16) at rest, with the servo targets there too."""
        q = self._check_q(q)
        ids = self.ids[self._actor(actor)]
        self.data.qpos[ids.all_qpos] = q[ids.all_motor] * ids.all_factor
        self.data.qvel[ids.all_dof] = 0.0
        self.data.ctrl[ids.actuators] = q * ids.factor
        self._mj.mj_forward(self.model, self.data)

    def set_targets(self, q: np.ndarray, actor: str = "self") -> None:
        """Servo targets for the 16 motors (radians, clipped to the joint ranges)."""
        q = self._check_q(q)
        ids = self.ids[self._actor(actor)]
        self.data.ctrl[ids.actuators] = (
            np.clip(q, kin.JOINT_RANGE[:, 0], kin.JOINT_RANGE[:, 1]) * ids.factor
        )

    def targets(self, actor: str = "self") -> np.ndarray:
        ids = self.ids[self._actor(actor)]
        return self.data.ctrl[ids.actuators] / ids.factor

    def step(self, control_steps: int = 1) -> None:
        """Advance ``control_steps`` control steps (each ``substeps`` x mj_step)."""
        n = int(control_steps) * self.substeps
        self._mj.mj_step(self.model, self.data, nstep=n)
        self.steps += n

    def joint_positions(self, actor: str = "self") -> np.ndarray:
        """(16,) motor angles in radians, named by :attr:`joint_names`."""
        ids = self.ids[self._actor(actor)]
        return self.data.qpos[ids.driven_qpos] / ids.factor

    def keypoints(self, actor: str = "self") -> np.ndarray:
        """(20, 3) world positions: the 16 joint anchors then 4 fingertips (thumb, index,
        middle, ring). Valid after a step or :meth:`forward`."""
        ids = self.ids[self._actor(actor)]
        return np.concatenate([self.data.xanchor[ids.driven], self.data.site_xpos[ids.tips]])

    def forward(self) -> None:
        self._mj.mj_forward(self.model, self.data)

    # --- objects ------------------------------------------------------------------------
    @staticmethod
    def _volume(grasp: str, size: np.ndarray) -> float:
        if grasp == "power":
            return np.pi * size[0] ** 2 * 2 * size[1]
        if grasp == "side":
            return 8 * size[0] * size[1] * size[2]
        return 4 / 3 * np.pi * size[0] ** 3

    def _resize(self, actor: str, grasp: str, size: np.ndarray) -> None:
        """Change an object's size at run time: geom size, its bounding sphere and box
        (MuJoCo derives both at compile time only), mass and inertia at the same density."""
        m = self.model
        o = self.ids[actor].objects[grasp]
        g, b = o["geom"], o["body"]
        full = self._nominal[grasp].copy()
        full[: len(size)] = size
        m.geom_size[g] = full
        if grasp == "power":
            r, h = full[0], full[1]
            m.geom_rbound[g] = np.hypot(r, h)
            m.geom_aabb[g, 3:] = (r, r, h)
            mass = self._density[grasp] * self._volume(grasp, full)
            m.body_inertia[b] = (mass * (3 * r * r + 4 * h * h) / 12,) * 2 + (mass * r * r / 2,)
        elif grasp == "side":
            m.geom_rbound[g] = np.linalg.norm(full)
            m.geom_aabb[g, 3:] = full
            mass = self._density[grasp] * self._volume(grasp, full)
            a, bb, c = 2 * full
            m.body_inertia[b] = (
                mass * (bb * bb + c * c) / 12,
                mass * (a * a + c * c) / 12,
                mass * (a * a + bb * bb) / 12,
            )
        else:
            r = full[0]
            m.geom_rbound[g] = r
            m.geom_aabb[g, 3:] = (r, r, r)
            mass = self._density[grasp] * self._volume(grasp, full)
            m.body_inertia[b] = (0.4 * mass * r * r,) * 3
        m.body_mass[b] = mass

    def _set_const(self) -> None:
        """mj_setConst after a mass change; it works at qpos0 in our MjData, so the state
        is kept aside and put back."""
        d = self.data
        keep = (
            d.qpos.copy(),
            d.qvel.copy(),
            d.ctrl.copy(),
            d.mocap_pos.copy(),
            d.mocap_quat.copy(),
            d.time,
            d.act.copy(),
        )
        self._mj.mj_setConst(self.model, d)
        d.qpos[:], d.qvel[:], d.ctrl[:], d.mocap_pos[:], d.mocap_quat[:] = keep[:5]
        d.time = keep[5]
        d.act[:] = keep[6]

    def _park_object(self, actor: str, grasp: str) -> None:
        o = self.ids[actor].objects[grasp]
        self._resize(actor, grasp, self._nominal[grasp])
        self.data.qpos[o["qpos"] : o["qpos"] + 7] = self._park[actor][grasp]
        self.data.qvel[o["dof"] : o["dof"] + 6] = 0.0

    def place_object(
        self, grasp: str, position_xy, size, yaw: float = 0.0, actor: str = "self"
    ) -> ObjectState:
        """Put the object of ``grasp`` upright on the table at ``position_xy`` (m, in the
        actor's own root frame) with ``size`` (can: radius, half height; card: half
        width, half thickness, half height; ball: radius) and heading ``yaw`` (rad); the
        actor's other objects go back to the shelf."""

        grasp_index(grasp)
        actor = self._actor(actor)
        size = np.asarray(size, dtype=float).ravel()
        need = {"power": 2, "side": 3, "precision": 1}[grasp]
        if size.shape != (need,) or not (np.isfinite(size).all() and (size > 0).all()):
            raise ValueError(
                f"size for {grasp} must be {need} positive numbers, got {size.tolist()}"
            )
        for g in self.ids[actor].objects:
            if g != grasp:
                self._park_object(actor, g)
        self._resize(actor, grasp, size)
        self._set_const()
        half_height = {
            "power": size[1] if need == 2 else 0,
            "side": size[-1],
            "precision": size[0],
        }[grasp]
        p_local = np.array([position_xy[0], position_xy[1], mdl.TABLE_TOP + half_height + 1e-4])
        H = self.actor_frame(actor)
        p = H[:3, :3] @ p_local + H[:3, 3]
        yaw_world = yaw + (np.radians(self.perspective) if actor == "other" else 0.0)
        quat = np.array([np.cos(yaw_world / 2), 0.0, 0.0, np.sin(yaw_world / 2)])
        o = self.ids[actor].objects[grasp]
        self.data.qpos[o["qpos"] : o["qpos"] + 3] = p
        self.data.qpos[o["qpos"] + 3 : o["qpos"] + 7] = quat
        self.data.qvel[o["dof"] : o["dof"] + 6] = 0.0
        self.active[actor] = grasp
        self._mj.mj_forward(self.model, self.data)
        return self.object_state(actor)

    def object_state(self, actor: str = "self") -> ObjectState | None:
        """Pose of the actor's active object in the world frame (None if none placed)."""
        actor = self._actor(actor)
        grasp = self.active[actor]
        if grasp is None:
            return None
        o = self.ids[actor].objects[grasp]
        q = self.data.qpos[o["qpos"] : o["qpos"] + 7]
        return ObjectState(
            grasp, q[:3].copy(), q[3:].copy(), self.model.geom_size[o["geom"]].copy()
        )

    def object_in_actor_frame(self, actor: str = "self") -> tuple[np.ndarray, np.ndarray]:
        """(position (3,), rotation (3, 3)) of the active object in the actor's root frame."""
        st = self.object_state(actor)
        if st is None:
            raise ValueError(f"no object placed for {actor}")
        R = np.empty(9)
        self._mj.mju_quat2Mat(R, st.quat)
        H = self.actor_frame(actor)
        Rw = H[:3, :3]
        return Rw.T @ (st.position - H[:3, 3]), Rw.T @ R.reshape(3, 3)

    def contacts(self, actor: str = "self") -> np.ndarray:
        """(5,) booleans: thumb, index, middle, ring/little, palm touch the active object."""
        actor = self._actor(actor)
        grasp = self.active[actor]
        out = np.zeros(5, dtype=bool)
        if grasp is None:
            return out
        g_obj = self.ids[actor].objects[grasp]["geom"]
        n = self.data.ncon
        if n:
            g1, g2 = self.data.contact.geom1[:n], self.data.contact.geom2[:n]
            touching = np.concatenate([g2[g1 == g_obj], g1[g2 == g_obj]])
            part = self.ids[actor].geom_part[touching]
            out[part[part >= 0]] = True
        return out

    def part_forces(self, actor: str = "self") -> np.ndarray:
        """(5,) normal contact forces (N) on the active object from the thumb, index,
        middle, ring/little and palm."""
        actor = self._actor(actor)
        grasp = self.active[actor]
        out = np.zeros(5)
        if grasp is None or self.data.ncon == 0:
            return out
        g_obj = self.ids[actor].objects[grasp]["geom"]
        part = self.ids[actor].geom_part
        f = np.zeros(6)
        for i in range(self.data.ncon):
            c = self.data.contact[i]
            other = c.geom2 if c.geom1 == g_obj else (c.geom1 if c.geom2 == g_obj else -1)
            if other >= 0 and part[other] >= 0:
                self._mj.mj_contactForce(self.model, self.data, i, f)
                out[part[other]] += abs(f[0])
        return out

    def grip_force(self, actor: str = "self") -> float:
        """Opposed grip (N): the smaller of thumb + palm and the fingers' normal forces on
        the object. Pushing from one side only scores 0."""
        f = self.part_forces(actor)
        return float(min(f[0] + f[4], f[1] + f[2] + f[3]))

    # --- the demonstrator ---------------------------------------------------------------
    def actor_frame(self, actor: str = "self") -> np.ndarray:
        """(4, 4) the actor's root frame in the world (identity for the robot)."""
        H = np.eye(4)
        if self._actor(actor) == "other":
            a = np.radians(self.perspective)
            c = workspace_axis()
            R = np.array(
                [[np.cos(a), -np.sin(a), 0.0], [np.sin(a), np.cos(a), 0.0], [0.0, 0.0, 1.0]]
            )
            H[:3, :3] = R
            H[:3, 3] = np.array([c[0], c[1], 0.0]) - R @ np.array([c[0], c[1], 0.0])
        return H

    def set_perspective(self, degrees: float) -> None:
        """Place the demonstrator at ``degrees`` about the vertical axis through the
        workspace (0 = in the robot's own place)."""
        if not self.demonstrator:
            raise ValueError("this ArmSim has no demonstrator (ArmSim(demonstrator=True))")
        self.perspective = float(degrees)
        H = self.actor_frame("other")
        self.data.mocap_pos[self._other_mocap] = H[:3, 3]
        a = np.radians(self.perspective)
        self.data.mocap_quat[self._other_mocap] = (np.cos(a / 2), 0.0, 0.0, np.sin(a / 2))

    # --- pictures -----------------------------------------------------------------------
    def render(
        self, camera: str = "eye", width: int = mdl.IMAGE_W, height: int = mdl.IMAGE_H
    ) -> np.ndarray:
        """(H, W, 3) uint8 picture; the renderer (and its GL context) is made on first use."""
        key = (width, height)
        if key not in self._renderers:
            self._renderers[key] = self._mj.Renderer(self.model, height, width)
        r = self._renderers[key]
        r.update_scene(self.data, camera=camera)
        return r.render()

    def close(self) -> None:
        for r in self._renderers.values():
            r.close()
        self._renderers.clear()

    # --- checks -------------------------------------------------------------------------
    def _actor(self, actor: str) -> str:
        if actor not in self.ids:
            raise ValueError(f"unknown actor '{actor}'; this ArmSim has {', '.join(self.ids)}")
        return actor

    @staticmethod
    def _check_q(q) -> np.ndarray:
        q = np.asarray(q, dtype=float).ravel()
        if q.shape != (N_JOINTS,) or not np.isfinite(q).all():
            raise ValueError(
                f"joint vector must be {N_JOINTS} finite numbers (radians), got shape {q.shape}"
            )
        return q


def workspace_axis() -> np.ndarray:
    """(x, y) of the vertical axis the perspectives turn about: the centre of the object
    placement range."""

    return np.asarray(WORKSPACE_CENTRE, dtype=float)
