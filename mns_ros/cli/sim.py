"""``mns sim snapshot``: a picture of the arm holding its object (right eye | overview)."""

from __future__ import annotations

import argparse
import os

from ._errors import CliError

ORDER = 22


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "sim",
        help="the MuJoCo scene: pictures of grasps",
        description="The simulated iCub right arm, table and objects.",
    )
    verbs = p.add_subparsers(dest="sim_verb", metavar="VERB")
    verbs.required = True
    s = verbs.add_parser(
        "snapshot",
        help="PNG of a grasp from the eye and an overview camera",
        description="Run one grasp with the trained arm and save the moment it holds "
        "the object, from the right eye and from an overview camera.",
    )
    s.add_argument("--grasp", required=True, choices=("power", "side", "precision"))
    s.add_argument("--out", required=True, metavar="FILE.png")
    s.add_argument("--seed", type=int, default=0, metavar="S", help="placement seed (default 0)")
    s.add_argument(
        "--model", default=None, metavar="DIR", help="motor model (default: packaged data/motor)"
    )
    s.add_argument(
        "--perspective",
        type=float,
        default=None,
        metavar="DEG",
        help="let the demonstrator grasp at this perspective (0, 90, 180, 270) instead",
    )
    s.set_defaults(func=run_snapshot)


def run_snapshot(args: argparse.Namespace) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")
    from ..models.io import ModelFileError
    from ..motor.snapshot import snapshot
    from ..motor.train import load_policy
    from .dataset import default_model

    if not args.out.lower().endswith(".png"):
        raise CliError(f"--out {args.out}: must be a .png file")
    try:
        policy = load_policy(args.model or default_model())
    except ModelFileError as exc:
        raise CliError(f"{exc} (train one with: mns motor train --out DIR)") from None
    try:
        info = snapshot(policy, args.grasp, args.out, seed=args.seed, perspective=args.perspective)
    except Exception as exc:
        if "OpenGL" in str(exc) or "GL" in type(exc).__name__ or "gl" in str(exc).lower():
            raise CliError(
                f"cannot render here ({exc}); try MUJOCO_GL=egl or MUJOCO_GL=osmesa", code=1
            ) from None
        raise
    print(
        f"wrote {args.out}: {info['grasp']} grasp by the {info['who']}, object "
        f"{info['lifted'] * 100:.1f} cm up"
    )
    return 0
