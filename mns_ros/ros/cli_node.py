"""A short-lived, hidden rclpy node for the ``mns`` command's graph verbs."""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager

import rclpy
from rclpy.executors import ExternalShutdownException


@contextmanager
def cli_node(purpose: str) -> Iterator[rclpy.node.Node]:
    """Yield a node named ``_mns_<purpose>_<pid>`` (the leading underscore hides it, as
    ros2cli hides its own). Ctrl-C or SIGTERM (rclpy's handler shuts the context down)
    ends the block with KeyboardInterrupt - also when what was running at that moment
    fails with an RCLError on the dead context instead of ExternalShutdownException (a
    wait set or timer created just after the shutdown)."""

    rclpy.init()
    node = rclpy.create_node(f"_mns_{purpose}_{os.getpid()}")
    try:
        yield node
    except ExternalShutdownException:
        raise KeyboardInterrupt from None
    except RuntimeError:  # rclpy's RCLError is one
        if rclpy.ok():
            raise
        raise KeyboardInterrupt from None
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
