"""Messages to arrays and back, with every check a node needs before it trusts an input.
A failed check raises :class:`BadMessage` with a short cause (the counter's name on
/diagnostics) and a detail naming the field, what was expected and what came."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from builtin_interfaces.msg import Time
from mns_msgs.msg import GraspEvent, Keypoints, SparseCode
from sensor_msgs.msg import Image, JointState

from ..body import GRASPS
from .errors import BadMessage

PHASES = (
    GraspEvent.PHASE_START,
    GraspEvent.PHASE_END,
    GraspEvent.PHASE_RESULT,
    GraspEvent.PHASE_ABANDONED,
)


# --- grasp events ------------------------------------------------------------------------
def check_event(msg: GraspEvent) -> GraspEvent:
    """``msg``, or BadMessage naming the first field of a GraspEvent out of its range."""
    if msg.phase not in PHASES:
        raise BadMessage(
            "bad_event",
            f"GraspEvent phase {msg.phase}, expected 0 (START), 1 (END), 2 (RESULT) or 3 "
            "(ABANDONED)",
        )
    if msg.grasp >= len(GRASPS):
        raise BadMessage(
            "bad_event", f"GraspEvent grasp {msg.grasp}, expected 0..{len(GRASPS) - 1}"
        )
    if msg.actor > GraspEvent.ACTOR_OTHER:
        raise BadMessage(
            "bad_event", f"GraspEvent actor {msg.actor}, expected 0 (SELF) or 1 (OTHER)"
        )
    if not 0 <= msg.perspective < 360:
        raise BadMessage(
            "bad_event", f"GraspEvent perspective {msg.perspective}, expected 0..359 deg"
        )
    if msg.actor == GraspEvent.ACTOR_SELF and msg.perspective != 0:
        raise BadMessage(
            "bad_event",
            f"GraspEvent of the robot's own grasp with perspective {msg.perspective}, expected 0",
        )
    if msg.sequence_id == 0:
        raise BadMessage("bad_event", "GraspEvent sequence_id 0 (ids start at 1)")
    return msg


# --- joint states ------------------------------------------------------------------------
def joint_positions(msg: JointState, names: Sequence[str]) -> np.ndarray:
    """The angles (radians) of ``names``, in that order, from a JointState. Extra joints
    (not ours) are ignored; every one of ours must be present and finite."""
    if len(msg.position) != len(msg.name):
        raise BadMessage(
            "wrong_length",
            f"JointState has {len(msg.name)} names but {len(msg.position)} positions",
        )
    index = {n: i for i, n in enumerate(msg.name)}
    if len(index) != len(msg.name):
        twice = sorted({n for n in msg.name if list(msg.name).count(n) > 1})
        raise BadMessage("repeated_joint_names", f"JointState names {', '.join(twice[:4])} twice")
    missing = [n for n in names if n not in index]
    if missing:
        unknown = [n for n in msg.name if n not in set(names)]
        hint = f"; unknown names: {', '.join(unknown[:4])}" if unknown else ""
        raise BadMessage(
            "unknown_joint_names",
            f"JointState lacks joints {', '.join(missing[:4])}"
            f"{' ...' if len(missing) > 4 else ''}{hint}",
        )
    q = np.array([msg.position[index[n]] for n in names], dtype=np.float64)
    if not np.isfinite(q).all():
        bad = [names[i] for i in np.flatnonzero(~np.isfinite(q))]
        raise BadMessage("nan", f"JointState position of {', '.join(bad[:4])} is not finite")
    return q


def command_targets(msg: JointState, names, current: np.ndarray) -> np.ndarray:
    """The 16 targets after a command: the named joints set, the others kept. BadMessage
    for unknown names, a length mismatch or non-finite values."""
    if len(msg.position) != len(msg.name):
        raise BadMessage(
            "wrong_length", f"command has {len(msg.name)} names but {len(msg.position)} positions"
        )
    index = {n: i for i, n in enumerate(names)}
    if len(set(msg.name)) != len(msg.name):
        raise BadMessage("repeated_joint_names", "command names a joint twice")
    unknown = [n for n in msg.name if n not in index]
    if unknown:
        raise BadMessage(
            "unknown_joint_names",
            f"command names unknown joint(s) {', '.join(unknown[:4])}; "
            f"the arm's are {', '.join(names[:3])}, ...",
        )
    if not msg.name:
        raise BadMessage("wrong_length", "command names no joint")
    q = np.asarray(msg.position, dtype=np.float64)
    if not np.isfinite(q).all():
        raise BadMessage("nan", "command holds NaN or infinite positions")
    out = current.copy()
    out[[index[n] for n in msg.name]] = q
    return out


# --- keypoints and retina ----------------------------------------------------------------
def keypoint_array(msg: Keypoints) -> np.ndarray:
    """The (20, 3) keypoint positions of a Keypoints message."""
    if len(msg.points) != Keypoints.N_POINTS:
        raise BadMessage(
            "wrong_length", f"Keypoints has {len(msg.points)} points, expected {Keypoints.N_POINTS}"
        )
    p = np.array([(pt.x, pt.y, pt.z) for pt in msg.points], dtype=np.float64)
    if not np.isfinite(p).all():
        raise BadMessage("nan", "Keypoints points hold NaN or infinite coordinates")
    return p


def retina_array(msg: Keypoints) -> np.ndarray:
    """The 40 retina values of a Keypoints message (each in [-1, 1])."""
    if len(msg.retina) != Keypoints.N_RETINA:
        raise BadMessage(
            "wrong_length", f"retina has {len(msg.retina)} values, expected {Keypoints.N_RETINA}"
        )
    r = np.asarray(msg.retina, dtype=np.float64)
    if not np.isfinite(r).all():
        raise BadMessage("nan", "retina holds NaN or infinite values")
    if np.abs(r).max() > 1.0 + 1e-6:
        raise BadMessage(
            "out_of_range",
            f"retina values must lie in [-1, 1], max |value| is {np.abs(r).max():.3g}",
        )
    return r


def keypoints_actor(msg: Keypoints) -> int:
    """The actor of a Keypoints message: 0 (SELF) or 1 (OTHER)."""
    if msg.actor > Keypoints.ACTOR_OTHER:
        raise BadMessage(
            "bad_actor", f"Keypoints actor {msg.actor}, expected 0 (SELF) or 1 (OTHER)"
        )
    return int(msg.actor)


# --- sparse codes ------------------------------------------------------------------------
def code_bits(msg: SparseCode, area: str, rows: int, cols: int) -> np.ndarray:
    """The binary code (rows*cols,) of a SparseCode from ``area`` on a rows x cols map."""
    if msg.area != area:
        raise BadMessage("wrong_area", f"SparseCode area '{msg.area}', expected '{area}'")
    if (msg.rows, msg.cols) != (rows, cols):
        raise BadMessage(
            "wrong_shape", f"SparseCode map {msg.rows}x{msg.cols}, expected {rows}x{cols}"
        )
    active = np.asarray(msg.active, dtype=np.int64)
    n = rows * cols
    if len(active) != msg.k:
        raise BadMessage("wrong_length", f"SparseCode k = {msg.k} but {len(active)} active units")
    if len(active) and (active.max() >= n):
        raise BadMessage(
            "code_too_large", f"SparseCode unit {active.max()} is outside the {rows}x{cols} map"
        )
    if len(np.unique(active)) != len(active):
        raise BadMessage("repeated_units", "SparseCode lists a unit twice")
    if len(msg.activations) not in (0, n):
        raise BadMessage(
            "wrong_length", f"SparseCode has {len(msg.activations)} activations, expected 0 or {n}"
        )
    if len(msg.activations) and not np.isfinite(np.asarray(msg.activations)).all():
        raise BadMessage("nan", "SparseCode activations hold NaN or infinite values")
    bits = np.zeros(n, dtype=np.float64)
    bits[active] = 1.0
    return bits


def code_active(msg: SparseCode, area: str, rows: int, cols: int, k: int) -> np.ndarray:
    """The active units of a code from ``area`` on a rows x cols map with k winners, in
    a grasp sequence; BadMessage naming what is wrong otherwise."""
    bits = code_bits(msg, area, rows, cols)
    if msg.k != k:
        raise BadMessage("wrong_k", f"SparseCode k = {msg.k}, the {area} map's codes have k = {k}")
    if msg.sequence_id == 0:
        raise BadMessage(
            "no_sequence", f"{area} code with sequence_id 0: it belongs to no grasp sequence"
        )
    return np.flatnonzero(bits)


def make_code(
    area: str,
    rows: int,
    cols: int,
    active: np.ndarray,
    seq: int,
    step: int,
    final: bool,
    stamp: Time,
    activations: np.ndarray | None = None,
    missing: int = 0,
    perspective: int = 0,
) -> SparseCode:
    msg = SparseCode(
        area=area,
        rows=rows,
        cols=cols,
        sequence_id=seq,
        step=step,
        final=final,
        missing_steps=int(missing),
        perspective=int(perspective),
    )
    idx = np.sort(np.asarray(active, dtype=np.uint16))
    msg.k = len(idx)
    msg.active = idx.tolist()
    if activations is not None:
        msg.activations = np.asarray(activations, dtype=np.float32).tolist()
    msg.header.stamp = stamp
    msg.header.frame_id = area
    return msg


# --- map pictures ------------------------------------------------------------------------
def activity_image(
    values: np.ndarray, rows: int, cols: int, stamp: Time, frame: str, scale: int = 8
) -> Image:
    """A mono8 picture of a map's activity (brighter = more active), each unit drawn as a
    scale x scale block so rqt_image_view or Foxglove show it at a readable size."""
    v = np.asarray(values, dtype=np.float64).reshape(rows, cols)
    lo, hi = float(v.min()), float(v.max())
    grey = np.zeros_like(v) if hi - lo < 1e-12 else (v - lo) / (hi - lo)
    pixels = np.kron((grey * 255.0).round().astype(np.uint8), np.ones((scale, scale), np.uint8))
    msg = Image(
        height=rows * scale, width=cols * scale, encoding="mono8", is_bigendian=0, step=cols * scale
    )
    msg.data = pixels.tobytes()
    msg.header.stamp = stamp
    msg.header.frame_id = frame
    return msg
