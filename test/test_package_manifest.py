"""package.xml declares, by its rosdep key, every package the code imports (so that
`rosdep install --from-paths src` leaves every node able to start), and nothing else."""

from __future__ import annotations

import ast
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

pytestmark = pytest.mark.unit

ROOT = Path(__file__).resolve().parents[1]

# Top-level import name -> rosdep key (rosdistro rosdep/python.yaml; ROS packages by name).
KEYS = {
    "numpy": "python3-numpy",
    "numba": "python3-numba",
    "mujoco": "python3-mujoco-pip",
    "rosbags": "python3-rosbags-pip",
    "mcap": "mcap-ros2-support",  # the pip key whose package depends on mcap
    "ruamel": "python3-ruamel.yaml",
    "yaml": "python3-yaml",
    "matplotlib": "python3-matplotlib",
    "PIL": "python3-pil",
    "tqdm": "python3-tqdm",
}
ROS_PACKAGES = {
    "rclpy",
    "std_msgs",
    "std_srvs",
    "sensor_msgs",
    "geometry_msgs",
    "diagnostic_msgs",
    "rosgraph_msgs",
    "builtin_interfaces",
    "rcl_interfaces",
    "ament_index_python",
    "rosidl_parser",
    "rosidl_runtime_py",
    "mns_msgs",
    "launch",
    "launch_ros",
}


def _imported() -> dict[str, str]:
    """Top-level module -> the first file importing it, over the package and launch files."""
    found: dict[str, str] = {}
    files = sorted((ROOT / "mns_ros").rglob("*.py")) + sorted((ROOT / "launch").glob("*.py"))
    for path in files:
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
                names = [node.module]
            else:
                continue
            for name in names:
                found.setdefault(name.split(".")[0], str(path.relative_to(ROOT)))
    return found


def _declared(tag: str) -> set[str]:
    root = ET.parse(ROOT / "package.xml").getroot()
    return {e.text.strip() for e in root.iter(tag)} | {e.text.strip() for e in root.iter("depend")}


def test_every_imported_package_is_declared_with_its_rosdep_key():
    third_party = {
        m: f
        for m, f in _imported().items()
        if m not in sys.stdlib_module_names and m not in ("mns_ros", "__future__")
    }
    unknown = {m: f for m, f in third_party.items() if m not in KEYS and m not in ROS_PACKAGES}
    assert not unknown, f"imports with no rosdep key in this test's table: {unknown}"
    want = {KEYS.get(m, m) for m in third_party}
    missing = want - _declared("exec_depend")
    assert not missing, f"package.xml lacks exec_depend for {sorted(missing)}"


def test_package_xml_declares_nothing_the_code_does_not_import():
    imported = {KEYS.get(m, m) for m in _imported()}
    extra = _declared("exec_depend") - imported
    assert not extra, f"package.xml declares what no module imports: {sorted(extra)}"
