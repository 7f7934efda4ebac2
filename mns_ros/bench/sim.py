"""``mns bench sim``: physics speed with the hand holding an object.

The hand is put around a can (reference grasp pose from the reference IK, the reference
closure of mns_ros.sim.tasks) and the can lifted, so contacts are active. Then, from the
same state:
- bare: ``mujoco.mj_step(model, data, nstep=N)``, MuJoCo alone;
- ours: the ArmSim control loop a node runs -- per control step set 16 targets, step
  ``substeps`` mj_steps, read the joint positions, keypoints and contacts.
Reports steps/s for both (medians of alternating blocks), our overhead over bare (median
of the pairwise ratios), and the real-time factor (simulated seconds per wall second). Floors
(issue 4): realtime_factor >= 10, overhead <= 20 %.
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np

from ..body import HOME
from ..sim import kinematics as kin
from ..sim import tasks
from ..sim.arm import ArmSim

FLOOR_REALTIME = 10.0
FLOOR_OVERHEAD = 0.20


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--seconds",
        type=float,
        default=0.5,
        metavar="S",
        help="wall time of one measurement block (default 0.5)",
    )
    parser.add_argument(
        "--repeats",
        type=int,
        default=8,
        metavar="N",
        help="bare/ours block pairs, alternating so both see the same load; "
        "medians are reported (default 8)",
    )


def _holding_sim():

    sim = ArmSim()
    pl = tasks.Placement("power", tasks.WORKSPACE_CENTRE, (0.026, 0.05), 0.0)
    sim.reset(HOME)
    st = sim.place_object("power", pl.xy, pl.size, pl.yaw)
    T = tasks.grasp_targets("power", st.position, pl.size, pl.yaw)
    q_g, _ = kin.solve_ik(T["grasp"].point, T["grasp"].position, T["grasp"].rotation, HOME[:7])
    q_l, _ = kin.solve_ik(T["lift"].point, T["lift"].position, T["lift"].rotation, q_g)
    pre = tasks.preshape("power")
    closure = np.clip(
        np.radians(tasks.REFERENCE_CLOSURE_DEG["power"]),
        kin.JOINT_RANGE[7:, 0],
        kin.JOINT_RANGE[7:, 1],
    )
    sim.set_posture(np.concatenate([q_g, pre]))
    for k in range(1, 7):
        sim.set_targets(np.concatenate([q_g, pre + (closure - pre) * k / 6]))
        sim.step()
    for k in range(1, 6):
        sim.set_targets(np.concatenate([q_g + (q_l - q_g) * k / 5, closure]))
        sim.step()
    sim.step(3)
    return sim, closure, q_l


def run(args: argparse.Namespace) -> dict:

    sim, closure, q_l = _holding_sim()
    m, d = sim.model, sim.data
    contacts = int(sim.contacts().sum())
    held = sim.object_state().position[2]
    start = mujoco.MjData(m)
    mujoco.mj_copyData(start, m, d)
    target = np.concatenate([q_l, closure])
    n_ctrl = 50  # control steps per timed block

    def bare(seconds: float) -> float:
        mujoco.mj_copyData(d, m, start)
        n, t0 = 0, time.perf_counter()
        while time.perf_counter() - t0 < seconds:
            mujoco.mj_step(m, d, nstep=n_ctrl * sim.substeps)
            n += n_ctrl * sim.substeps
        return n / (time.perf_counter() - t0)

    def ours(seconds: float) -> float:
        mujoco.mj_copyData(d, m, start)
        n, t0 = 0, time.perf_counter()
        while time.perf_counter() - t0 < seconds:
            for _ in range(n_ctrl):
                sim.set_targets(target)
                sim.step()
                sim.joint_positions()
                sim.keypoints()
                sim.contacts()
            n += n_ctrl * sim.substeps
        return n / (time.perf_counter() - t0)

    b, o = [], []
    for _ in range(max(1, args.repeats)):  # alternate, so both see the same load
        b.append(bare(args.seconds))
        o.append(ours(args.seconds))
    b, o = np.array(b), np.array(o)
    bare_rate, our_rate = float(np.median(b)), float(np.median(o))
    overhead = float(np.median(b / o)) - 1.0  # pairwise: each pair shares its moment's load
    mujoco.mj_copyData(d, m, start)
    sim.step(13)
    still_held = sim.object_state().position[2] > held - 0.01
    dt = float(m.opt.timestep)
    result = dict(
        steps_per_s=our_rate,
        bare_steps_per_s=bare_rate,
        realtime_factor=our_rate * dt,
        bare_realtime_factor=bare_rate * dt,
        overhead=overhead,
        timestep=dt,
        substeps=sim.substeps,
        contacts_hand_object=contacts,
        object_held=bool(still_held),
        floors=dict(realtime_factor=FLOOR_REALTIME, overhead=FLOOR_OVERHEAD),
    )
    result["meets_floors"] = bool(
        result["realtime_factor"] >= FLOOR_REALTIME and result["overhead"] <= FLOOR_OVERHEAD
    )
    sim.close()
    return result
