"""ament_python set-up for mns_ros: installs the package, its ament index marker, the
package manifest, parameter files, launch files and the shipped run (runs/default), and one
console script per node."""

import os
from glob import glob

from setuptools import find_packages, setup

package_name = "mns_ros"

# One executable per node kind (`ros2 run mns_ros NAME`) plus the `mns` command.
NODES = ("arm_sim", "cacla_motor", "camera", "msom", "bal_pf", "stsa")
console_scripts = [f"{n} = mns_ros.nodes.{n}:main" for n in NODES] + [
    "mns = mns_ros.cli:main",
]

# The shipped trained run (what the nodes load by default), every file in its place.
shipped_run = [
    ("share/" + package_name + "/" + d, [os.path.join(d, f) for f in files])
    for d, _, files in os.walk("runs/default")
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
        ("share/" + package_name + "/launch", glob("launch/*.launch.py")),
    ]
    + shipped_run,
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="mns_ros developers",
    maintainer_email="mns_ros@example.org",
    description="Robotic mirror-neuron-system model (Rebrova 2013) as a ROS 2 node graph.",
    license="Apache-2.0",
    python_requires=">=3.10",
    entry_points={"console_scripts": console_scripts},
)
