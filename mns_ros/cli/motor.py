"""``mns motor train|eval``: the executive module (two CACLA networks, thesis 5.1.1)."""

from __future__ import annotations

import argparse
import json
import os

from ..argtypes import positive_int
from ._errors import CliError
from ._progress import bars

ORDER = 20


def register(sub: argparse._SubParsersAction) -> None:
    from ..motor.train import Profile

    d = Profile()
    p = sub.add_parser(
        "motor",
        help="train or evaluate the grasping arm (CACLA reach + grasp)",
        description="The executive module: reach and grasp networks learned by CACLA "
        "in the MuJoCo scene.",
    )
    verbs = p.add_subparsers(dest="motor_verb", metavar="VERB")
    verbs.required = True
    t = verbs.add_parser(
        "train",
        help="train reach (kinematic) then grasp (physics) networks",
        description="Train the executive module and write DIR/executive.npz, "
        "DIR/training.json and DIR/training.png.",
    )
    t.add_argument(
        "--episodes",
        type=positive_int,
        default=d.grasp_episodes,
        metavar="N",
        help=f"grasp-network episodes in physics (default {d.grasp_episodes})",
    )
    t.add_argument(
        "--reach-episodes",
        type=positive_int,
        default=d.reach_episodes,
        metavar="M",
        help=f"reach-network episodes on the arm's kinematics (default {d.reach_episodes})",
    )
    t.add_argument("--seed", type=int, default=d.seed, metavar="S", help="random seed (default 0)")
    t.add_argument(
        "--grasp-cacla",
        choices=("var", "plain"),
        default=d.grasp_cacla,
        help="grasp network's learning rule: plain = Algorithm 1 as in the thesis, var = "
        f"CACLA+Var, actor steps scaled by delta/std (default {d.grasp_cacla})",
    )
    t.add_argument("--out", required=True, metavar="DIR", help="model directory to write")
    t.add_argument("--quiet", action="store_true", help="no progress bars")
    t.set_defaults(func=run_train)
    e = verbs.add_parser(
        "eval",
        help="grasp success per type on fresh placements",
        description="Deterministic grasps of placements not used in training; success "
        "= lifted >= 5 cm and held >= 1 s.",
    )
    e.add_argument("model", metavar="DIR", help="model directory (or executive.npz)")
    e.add_argument(
        "--trials", type=positive_int, default=50, metavar="N", help="grasps per type (default 50)"
    )
    e.add_argument("--seed", type=int, default=0, metavar="S", help="placement seed (default 0)")
    e.add_argument("--json", action="store_true", help="print JSON")
    e.set_defaults(func=run_eval)


def run_train(args: argparse.Namespace) -> int:
    from ..motor.train import Profile, train

    if os.path.exists(args.out) and not os.path.isdir(args.out):
        raise CliError(f"--out {args.out}: exists and is not a directory")
    s = train(
        Profile(args.reach_episodes, args.episodes, args.seed, args.grasp_cacla),
        args.out,
        progress=bars(args.quiet),
    )
    last = s["grasp_curve"][-1] if s["grasp_curve"] else {}
    print(
        f"wrote {args.out}/executive.npz  (reach {s['reach_seconds']:.0f} s, grasp "
        f"{s['grasp_seconds']:.0f} s; "
        f"reach within 4 mm {s['reach_eval_kinematic']['reached']:.2f}; last training success "
        + ", ".join(f"{g} {last.get(g, 0):.2f}" for g in ("power", "side", "precision"))
        + ")"
    )
    print(f"next: mns motor eval {args.out}")
    return 0


def run_eval(args: argparse.Namespace) -> int:
    from ..models.io import ModelFileError
    from ..motor.train import evaluate, load_policy

    try:
        policy = load_policy(args.model)
    except ModelFileError as exc:
        raise CliError(str(exc)) from None
    result = evaluate(policy, args.trials, args.seed, progress=bars(args.json))
    if args.json:
        print(json.dumps(result))
    else:
        for g, v in result["success"].items():
            L = result["sequence_length"][g]
            print(f"{g:<10} success {v:.2f}  ({args.trials} trials, {L['min']}-{L['max']} steps)")
    return 0
