"""The node graph as data: which executables run under which names with which fixed
parameters. ``mns up``, the launch file and the tests all start the graph from this list,
so they cannot drift apart."""

from __future__ import annotations

import os
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field


@dataclass(frozen=True)
class NodeSpec:
    executable: str  # console script = module mns_ros.nodes.<executable>
    name: str  # node name (and process name in `mns up`)
    params: Mapping[str, object] = field(default_factory=dict)  # fixed by the graph

    @property
    def module(self) -> str:
        return f"mns_ros.nodes.{self.executable}"


GRAPH: tuple[NodeSpec, ...] = (
    NodeSpec("arm_sim", "arm_sim"),
    NodeSpec("cacla_motor", "cacla_motor"),
    NodeSpec("camera", "camera"),
    NodeSpec("msom", "f5", {"area": "F5"}),
    NodeSpec("msom", "stsp", {"area": "STSp"}),
    NodeSpec("bal_pf", "bal_pf"),
    NodeSpec("stsa", "stsa"),
)


# Nodes with a run_dir parameter (`mns up --run` and the launch file's run_dir set it).
RUN_DIR_NODES: tuple[str, ...] = ("cacla_motor", "camera", "f5", "stsp", "bal_pf", "stsa")


def share_path(*parts: str) -> str:
    """A file of the package: from the source checkout when running from one, else from
    the installed share/mns_ros (the ament index on a ROS install, else this prefix)."""
    here = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    if os.path.exists(os.path.join(here, "package.xml")):  # a source checkout (or editable install)
        return os.path.join(here, *parts)
    try:
        from ament_index_python.packages import get_package_share_directory

        return os.path.join(get_package_share_directory("mns_ros"), *parts)
    except Exception:
        return os.path.join(sys.prefix, "share", "mns_ros", *parts)


def default_params_file() -> str:
    """config/mns.yaml of a source checkout, else the installed share/mns_ros/config copy."""
    return share_path("config", "mns.yaml")


def ros_args(
    spec: NodeSpec, params_file: str | None, overrides: Mapping[str, object] = {}
) -> list[str]:
    """The ``--ros-args`` of one node: its name, the params file, then fixed and given values."""
    args = ["--ros-args", "-r", f"__node:={spec.name}"]
    if params_file:
        args += ["--params-file", params_file]
    for key, value in {**spec.params, **overrides}.items():
        args += ["-p", f"{key}:={_param_text(value)}"]
    return args


def command(
    spec: NodeSpec, params_file: str | None, overrides: Mapping[str, object] = {}
) -> list[str]:
    """argv that runs one node with this interpreter (``python -m``, so no PATH is needed)."""
    return [sys.executable, "-m", spec.module, *ros_args(spec, params_file, overrides)]


def select(names: Sequence[str] | None) -> tuple[NodeSpec, ...]:
    if not names:
        return GRAPH
    known = {s.name: s for s in GRAPH}
    unknown = [n for n in names if n not in known]
    if unknown:
        raise ValueError(f"unknown node {', '.join(unknown)}; the graph has {', '.join(known)}")
    return tuple(known[n] for n in names)


def _param_text(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value)
