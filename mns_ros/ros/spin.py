"""The end of every executable's ``main``: spin one node until Ctrl-C or SIGTERM, then
free its DDS entities before the context goes."""

from __future__ import annotations

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node


def spin_until_stopped(node: Node) -> int:
    """Spin ``node`` until it is interrupted; destroy it and shut rclpy down. Returns 0,
    the exit status of a process that was stopped as asked."""
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0
