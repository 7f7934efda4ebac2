"""The repository as a colcon workspace holds it: the README's colcon line builds mns_msgs
and mns_ros (also with --symlink-install), and every node of the graph starts from the
install space as `ros2 run mns_ros NAME` starts it, loads the shipped run and the
executive policy from the installed share/mns_ros, comes up, matches its peers, and the
graph performs and recognises a grasp.

colcon comes from .venv-colcon (`make colcon-env`): the ROS wheels, the project's
third-party packages and pinned colcon, but neither mns_ros nor mns_msgs, so everything of
the project the nodes load comes from the install space. The venv's root on
AMENT_PREFIX_PATH plays the part of a sourced /opt/ros."""

from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
from pathlib import Path

import pytest
from helpers import client_of

from mns_ros.graph import GRAPH
from mns_ros.pipeline.rundir import RunDir

pytestmark = [pytest.mark.graph, pytest.mark.slow, pytest.mark.timeout(3600)]  # builds

ROOT = Path(__file__).resolve().parents[1]
COLCON_VENV = ROOT / ".venv-colcon"


def readme_colcon_line() -> list[str]:
    """The one `colcon build` line of the README, as argv."""
    lines = re.findall(r"^(colcon build[^\n#]*)", (ROOT / "README.md").read_text(), re.M)
    assert len(lines) == 1, f"the README should give one colcon build line, has {lines}"
    return shlex.split(lines[0])


def workspace_env() -> dict[str, str]:
    if not (COLCON_VENV / "bin" / "colcon").exists():
        pytest.fail(f"no colcon in {COLCON_VENV}: run `make colcon-env` (make test does)")
    env = dict(os.environ)
    for key in ("PYTHONPATH", "AMENT_PREFIX_PATH", "CMAKE_PREFIX_PATH", "COLCON_PREFIX_PATH"):
        env.pop(key, None)
    env.update(
        VIRTUAL_ENV=str(COLCON_VENV),
        PATH=f"{COLCON_VENV / 'bin'}{os.pathsep}{env['PATH']}",
        AMENT_PREFIX_PATH=str(COLCON_VENV),
    )
    return env


def clone_into(src: Path) -> None:
    """The checkout's files as a clone has them (tracked and new, nothing ignored)."""
    names = subprocess.run(
        ["git", "ls-files", "-z", "-co", "--exclude-standard"],
        cwd=ROOT,
        capture_output=True,
        check=True,
    ).stdout.split(b"\0")
    for name in filter(None, names):
        rel = os.fsdecode(name)
        if (ROOT / rel).is_file():
            (src / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / rel, src / rel)


def build(ws: Path, env: dict[str, str], *extra: str) -> subprocess.CompletedProcess:
    out = subprocess.run(
        [*readme_colcon_line(), *extra],
        cwd=ws,
        env=env,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    return out


def in_install(install: Path, *argv: str) -> list[str]:
    """argv run in a shell that sourced the install space's setup.bash (as a user does)."""
    return ["bash", "-c", f'source "{install}/setup.bash" && exec "$0" "$@"', *argv]


@pytest.fixture(scope="module")
def install(tmp_path_factory):
    env = workspace_env()
    ws = tmp_path_factory.mktemp("ws")
    clone_into(ws / "src" / "mns_ros")
    out = build(ws, env)
    assert "Finished <<< mns_msgs" in out.stdout and "Finished <<< mns_ros" in out.stdout
    warm = subprocess.run(
        in_install(ws / "install", "python", "-m", "mns_ros.models.warmup"),
        cwd=ws,  # not the checkout: `python -m` would import its mns_ros
        env=env,
        capture_output=True,
        text=True,
        timeout=1800,  # about 70 s on an idle 2-core machine
    )
    assert warm.returncode == 0, warm.stderr[-2000:]
    return ws / "install", env


def test_symlink_install_builds_both_packages_from_the_readme_line(tmp_path):
    env = workspace_env()
    ws = tmp_path / "ws"
    clone_into(ws / "src" / "mns_ros")
    build(ws, env, "--symlink-install")
    probe = "import mns_ros.graph, mns_msgs.msg as m; print(mns_ros.graph.__file__, m.SparseCode)"
    out = subprocess.run(
        in_install(ws / "install", "python", "-c", probe),
        cwd=ws,
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert out.returncode == 0, out.stderr[-2000:]
    # a symlink install runs the sources in the workspace
    assert os.path.realpath(out.stdout.split()[0]).startswith(str(ws / "src" / "mns_ros"))


def test_every_node_starts_from_the_install_space_and_the_graph_grasps(
    install, processes, ros_node, tmp_path
):
    prefix, env = install
    exe_dir = prefix / "mns_ros" / "lib" / "mns_ros"
    fast = {"arm_sim": ["-p", "real_time_factor:=4.0"], "cacla_motor": ["-p", "hold:=0.4"]}
    for spec in GRAPH:
        exe = exe_dir / spec.executable  # where `ros2 run mns_ros NAME` looks
        assert os.access(exe, os.X_OK), f"no executable {exe}"
        with open(tmp_path / f"{spec.name}.log", "w") as log:
            processes(
                *in_install(prefix, str(exe), "--ros-args", *fast.get(spec.name, [])),
                cwd=tmp_path,
                env=env,
                stdout=log,
                stderr=subprocess.STDOUT,
            )
    client = client_of(ros_node, RunDir(ROOT / "runs" / "default").validate())
    client.wait_ready(180)  # every node up, matched to its peers and to us both ways
    result = client.grasp("power", actor="demonstrator", perspective=0, timeout=180)
    assert result.ok, (result.status, result.reason)
    assert len(result.mirror) == 16 and "mirror" in result.recognized
    # the shipped run and the executive policy were found in the installed share/mns_ros
    share = prefix / "mns_ros" / "share" / "mns_ros"
    assert f"{share}/data/motor/executive.npz" in (tmp_path / "cacla_motor.log").read_text()
    for name in ("f5", "stsp", "bal_pf", "stsa"):
        assert f"{share}/runs/default" in (tmp_path / f"{name}.log").read_text(), name
