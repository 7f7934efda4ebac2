"""ament_python set-up for mns_ros: installs the package, its ament index marker, the
package manifest, parameter files, launch files, the shipped run (runs/default), the
committed executive module and dataset (data/), and one console script per node of the
graph declaration (mns_ros/graph.py) plus the generic ``msom`` and the ``mns`` command."""

import importlib.util
import os
import sys
from glob import glob

from setuptools import find_packages, setup

package_name = "mns_ros"
here = os.path.dirname(os.path.abspath(__file__))

# The graph declaration, loaded by path: plain Python, no import of the package itself.
_spec = importlib.util.spec_from_file_location(
    "mns_graph", os.path.join(here, "mns_ros", "graph.py")
)
graph = importlib.util.module_from_spec(_spec)
sys.modules["mns_graph"] = graph  # dataclasses look their module up
_spec.loader.exec_module(graph)


def tree(top):
    """data_files entries for every file under ``top``, each in its place in share/."""
    return [
        (os.path.join("share", package_name, d), [os.path.join(d, f) for f in files])
        for d, _, files in os.walk(top)
        if files
    ]


setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
        ("share/" + package_name + "/config/dds", glob("config/dds/*.xml")),
        ("share/" + package_name + "/launch", glob("launch/*.launch.py")),
    ]
    + tree("runs/default")
    + tree("data"),
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="mns_ros developers",
    maintainer_email="mns_ros@example.org",
    description="Robotic mirror-neuron-system model (Rebrova 2013) as a ROS 2 node graph.",
    license="Apache-2.0",
    python_requires=">=3.10",
    entry_points={"console_scripts": graph.console_scripts()},
)
