"""Files the package ships: from the source checkout when running from one (or from an
editable install), else from the installed ``share/mns_ros`` (found through the ament
index on a ROS install, else under this interpreter's prefix)."""

from __future__ import annotations

import os
import sys

__all__ = [
    "default_dataset",
    "default_motor_dir",
    "default_params_file",
    "resolve_run_dir",
    "share_path",
    "shipped_run_dir",
]

PACKAGE = "mns_ros"
SHIPPED_RUN = os.path.join("runs", "default")
MOTOR_DIR = os.path.join("data", "motor")
DATASET = os.path.join("data", "grasps.npz")


def _checkout() -> str | None:
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    return here if os.path.exists(os.path.join(here, "package.xml")) else None


def share_path(*parts: str) -> str:
    """A file of the package, by its path relative to the repository root."""
    root = _checkout()
    if root is not None:
        return os.path.join(root, *parts)
    try:
        from ament_index_python.packages import (  # noqa: PLC0415 - only on a ROS install
            PackageNotFoundError,
            get_package_share_directory,
        )
    except ImportError:
        return os.path.join(sys.prefix, "share", PACKAGE, *parts)
    try:
        return os.path.join(get_package_share_directory(PACKAGE), *parts)
    except PackageNotFoundError:
        return os.path.join(sys.prefix, "share", PACKAGE, *parts)


def shipped_run_dir() -> str:
    """The trained run the repository ships (``mns train`` made it): what the nodes load
    when their ``run_dir`` parameter is empty."""
    return share_path(SHIPPED_RUN)


def resolve_run_dir(value: str) -> str:
    """A ``run_dir`` parameter's directory: the given one (``~`` expanded, absolute), or
    the shipped run for an empty value."""
    return os.path.abspath(os.path.expanduser(value)) if value else shipped_run_dir()


def default_motor_dir() -> str:
    """The committed executive module (``data/motor``: the trained CACLA policy)."""
    return share_path(MOTOR_DIR)


def default_dataset() -> str:
    """The committed grasp dataset (``data/grasps.npz``)."""
    return share_path(DATASET)


def default_params_file() -> str:
    """Every node's parameters (``config/mns.yaml``)."""
    return share_path("config", "mns.yaml")
