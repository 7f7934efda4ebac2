"""The mns_ros node graph for a real ROS 2 install (after colcon build:
`ros2 launch mns_ros mns.launch.py`). Built from mns_ros.graph.GRAPH, the declaration
`mns up` and the tests start from, so they cannot drift apart: one process per node,
each with the parameters file and the parameters the graph fixes (the MSOM's area).

Arguments:
  params_file:=FILE   parameters of every node (default: the installed config/mns.yaml)
  run_dir:=DIR        trained run for every node that loads one (default: the file's
                      run_dir; empty there = the shipped run)
  namespace:=NS       start the whole graph in namespace NS (default: none)
  respawn:=true       start a node again when it exits (default false), after
                      respawn_delay:=S seconds (default 1.0), at most
                      respawn_max_retries:=N times per node (default 3; -1: no limit)
"""

from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from launch import LaunchDescription
from mns_ros.graph import GRAPH
from mns_ros.paths import default_params_file


def _nodes(context):
    params_file = LaunchConfiguration("params_file").perform(context)
    run_dir = LaunchConfiguration("run_dir").perform(context)
    namespace = LaunchConfiguration("namespace").perform(context)
    respawn = LaunchConfiguration("respawn").perform(context).lower() in ("true", "1", "yes")
    retries = int(LaunchConfiguration("respawn_max_retries").perform(context))
    delay = float(LaunchConfiguration("respawn_delay").perform(context))
    nodes = []
    for spec in GRAPH:
        overrides = dict(spec.fixed)
        if run_dir and spec.loads_run:
            overrides["run_dir"] = run_dir
        nodes.append(
            Node(
                package="mns_ros",
                executable=spec.executable,
                name=spec.name,
                namespace=namespace,
                output="screen",
                parameters=[params_file, overrides],
                respawn=respawn,
                respawn_delay=delay,
                respawn_max_retries=retries,
            )
        )
    return nodes


def generate_launch_description() -> LaunchDescription:
    return LaunchDescription(
        [
            DeclareLaunchArgument(
                "params_file",
                default_value=default_params_file(),
                description="parameters of every node (ros__parameters form)",
            ),
            DeclareLaunchArgument(
                "run_dir",
                default_value="",
                description="trained run directory; empty: the params file's",
            ),
            DeclareLaunchArgument(
                "namespace", default_value="", description="the graph's namespace"
            ),
            DeclareLaunchArgument(
                "respawn", default_value="false", description="restart nodes that exit"
            ),
            DeclareLaunchArgument(
                "respawn_max_retries",
                default_value="3",
                description="restarts per node (-1: no limit)",
            ),
            DeclareLaunchArgument(
                "respawn_delay", default_value="1.0", description="seconds before a restart"
            ),
            OpaqueFunction(function=_nodes),
        ]
    )
