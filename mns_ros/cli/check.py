"""``mns check``: is this machine ready? ROS 2 between processes for every mns_msgs type,
MuJoCo physics, offscreen rendering. Prints a table; exit 1 if something essential fails."""

from __future__ import annotations

import argparse
import os
import time

from ._errors import CliError

ORDER = 90


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "check",
        help="check that ROS 2, mns_msgs and MuJoCo work here",
        description="Round-trip every mns_msgs type between two processes over "
        "DDS, step MuJoCo, and try offscreen rendering.",
    )
    p.add_argument(
        "--timeout",
        type=float,
        default=15.0,
        metavar="S",
        help="seconds to wait for each cross-process message (default 15)",
    )
    p.set_defaults(func=run)


def ros_round_trips(timeout: float) -> list[tuple[str, bool, str]]:
    """For each mns_msgs type: a child process publishes a sample, this one receives it."""
    import rclpy

    from ..ros.cli_node import cli_node
    from ..ros.introspect import import_type
    from ..ros.procs import start_python, stop
    from ..ros.samples import MNS_MSG_TYPES, same_message, sample_message
    from ..ros.waits import poll_until, subscription_qos

    results = []
    with cli_node("check") as node:
        for type_name in MNS_MSG_TYPES:
            topic = f"/mns_check/{type_name.rsplit('/', 1)[1].lower()}_{os.getpid()}"
            child = start_python(["mns_ros.ros.sample_publisher", type_name, topic])
            got: list = []
            sub = None
            try:
                t0 = time.monotonic()
                if not poll_until(lambda t=topic: node.count_publishers(t) > 0, timeout):
                    results.append((type_name, False, f"no publisher discovered in {timeout:g} s"))
                    continue
                sub = node.create_subscription(
                    import_type(type_name), topic, got.append, subscription_qos(node, topic)
                )
                ok = poll_until(lambda g=got: bool(g), timeout, node)
                dt = time.monotonic() - t0
                if not ok:
                    results.append((type_name, False, f"no message within {timeout:g} s"))
                elif not same_message(got[0], sample_message(type_name)):
                    results.append((type_name, False, "message arrived changed"))
                else:
                    results.append(
                        (type_name, True, f"pid {child.pid} -> pid {os.getpid()} in {dt:.2f} s")
                    )
            finally:
                if sub is not None:
                    node.destroy_subscription(sub)
                stop(child)
    rclpy.try_shutdown()
    return results


def mujoco_check() -> tuple[bool, str]:
    import mujoco

    model = mujoco.MjModel.from_xml_string(
        "<mujoco><worldbody><body pos='0 0 1'><freejoint/><geom size='0.1'/></body>"
        "<geom type='plane' size='1 1 .1'/></worldbody></mujoco>"
    )
    data = mujoco.MjData(model)
    for _ in range(500):
        mujoco.mj_step(model, data)
    return bool(
        data.qpos[2] < 0.2
    ), f"mujoco {mujoco.__version__}: a ball fell to z={data.qpos[2]:.3f} m"


def render_check() -> tuple[bool, str]:
    try:
        import mujoco

        model = mujoco.MjModel.from_xml_string(
            "<mujoco><worldbody><geom size='0.1'/></worldbody></mujoco>"
        )
        with mujoco.Renderer(model, 48, 64) as renderer:
            renderer.update_scene(mujoco.MjData(model))
            pixels = renderer.render()
        return (
            True,
            f"MUJOCO_GL={os.environ['MUJOCO_GL']}: rendered {pixels.shape[1]}x{pixels.shape[0]}",
        )
    except Exception as exc:
        return False, f"MUJOCO_GL={os.environ.get('MUJOCO_GL')}: {type(exc).__name__}: {exc}"


def run(args: argparse.Namespace) -> int:
    # Headless rendering must be chosen before mujoco is first imported.
    os.environ.setdefault("MUJOCO_GL", "egl")
    rows: list[tuple[str, bool, str, bool]] = []
    for type_name, ok, note in ros_round_trips(args.timeout):
        rows.append((f"ROS 2 {type_name}", ok, note, True))
    ok, note = mujoco_check()
    rows.append(("MuJoCo physics", ok, note, True))
    ok, note = render_check()
    rows.append(("offscreen rendering (pictures only)", ok, note, False))
    width = max(len(r[0]) for r in rows)
    discovery = os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "(unset: SUBNET)")
    if os.environ.get("MNS_DDS_LOOPBACK"):
        discovery = "LOCALHOST (loopback only: " + os.environ["FASTDDS_DEFAULT_PROFILES_FILE"] + ")"
    print(
        f"ROS_DOMAIN_ID={os.environ.get('ROS_DOMAIN_ID', '0')} "
        f"ROS_AUTOMATIC_DISCOVERY_RANGE={discovery}"
    )
    for name, ok, note, _ in rows:
        print(f"{name:<{width}}  {'ok  ' if ok else 'FAIL'}  {note}")
    failed = [r[0] for r in rows if r[3] and not r[1]]
    if failed:
        raise CliError(f"{len(failed)} essential check(s) failed: {', '.join(failed)}", code=1)
    return 0
