"""Test-wide ROS 2 isolation: loopback discovery only, a domain id of this run's own, and
logs in a temporary folder. Set before any test imports rclpy; child processes inherit it."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile

import pytest

from mns_ros.ros.dds import apply_loopback
from mns_ros.ros.domain import claim_domain_id

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"  # never multicast on the LAN
os.environ["ROS_DOMAIN_ID"] = str(claim_domain_id())
_LOG_DIR = tempfile.mkdtemp(prefix="mns_ros-test-logs-")
os.environ["ROS_LOG_DIR"] = _LOG_DIR
os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.pop("ROS_STATIC_PEERS", None)
apply_loopback()  # every DDS socket of the run's processes on loopback (mns_ros.ros.dds)


def pytest_report_header(config):
    return (
        f"ROS_DOMAIN_ID={os.environ['ROS_DOMAIN_ID']} ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST "
        f"(DDS profile {os.environ.get('FASTDDS_DEFAULT_PROFILES_FILE', 'none')}) "
        f"ROS_LOG_DIR={_LOG_DIR}"
    )


def pytest_collection_modifyitems(config, items):
    """Every test says what it needs: unit (in-process) or graph (processes over DDS)."""
    unmarked = [i.nodeid for i in items if not any(i.iter_markers(n) for n in ("unit", "graph"))]
    if unmarked:
        raise pytest.UsageError(f"tests without a unit or graph marker: {unmarked[:5]}")


def pytest_sessionfinish(session, exitstatus):
    if exitstatus == 0:
        shutil.rmtree(_LOG_DIR, ignore_errors=True)
    else:  # the nodes' logs are what tells why a graph test failed: keep them
        print(f"\nnode logs of this failed run kept in {_LOG_DIR}")


@pytest.fixture
def processes():
    """Start child processes for a test; every one is stopped by its PID afterwards."""
    from mns_ros.ros.procs import stop

    started: list[subprocess.Popen] = []

    def start(*args: str, **kwargs) -> subprocess.Popen:
        proc = subprocess.Popen(list(args), **kwargs)
        started.append(proc)
        return proc

    yield start
    for proc in started:
        stop(proc)


@pytest.fixture
def mns():
    """Run the installed ``mns`` command; returns CompletedProcess with text output."""
    exe = os.path.join(os.path.dirname(sys.executable), "mns")

    def run(*args: str, timeout: float = 60.0) -> subprocess.CompletedProcess:
        return subprocess.run([exe, *args], capture_output=True, text=True, timeout=timeout)

    return run


@pytest.fixture
def ros_node():
    """An rclpy node in this process, on a context of its own, with a spin helper."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node(f"test_node_{os.getpid()}", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    node.executor_for_test = executor
    yield node
    executor.shutdown()
    node.destroy_node()
    rclpy.try_shutdown(context=context)


@pytest.fixture(scope="session")
def graph_run(tmp_path_factory):
    """A small trained run the graph's nodes load, made in a few seconds
    (mns_ros.pipeline.plumbing: an untrained arm moves, the maps train a few epochs)."""
    from mns_ros.pipeline.plumbing import plumbing_run

    return plumbing_run(tmp_path_factory.mktemp("graph_run") / "run")


@pytest.fixture(scope="session")
def demo_recording(graph_run, tmp_path_factory):
    """One `mns demo --record` on the small run, shared by the demo and the replay tests:
    the robot's own grasps (two per type) and one held-out instance per type seen from the
    four perspectives, at 4x real time, recorded into a bag. Returns (CompletedProcess,
    the demo's JSON result or None, the bag's path, the picture's path)."""
    import json
    from types import SimpleNamespace

    tmp = tmp_path_factory.mktemp("demo")
    bag, picture = tmp / "demo_bag", tmp / "codes.png"
    exe = os.path.join(os.path.dirname(sys.executable), "mns")
    out = subprocess.run(
        [
            exe,
            "demo",
            "--run",
            str(graph_run.path),
            "--own",
            "2",
            "--instances",
            "1",
            "--rate",
            "4",
            "--json",
            "--figure",
            str(picture),
            "--record",
            str(bag),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    try:
        result = json.loads(out.stdout.strip().splitlines()[-1])
    except (ValueError, IndexError):
        result = None
    return SimpleNamespace(proc=out, result=result, bag=bag, picture=picture)
