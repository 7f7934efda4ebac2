"""The end of every executable's ``main``: spin one node until Ctrl-C or SIGTERM, then
free its DDS entities before the context goes."""

from __future__ import annotations

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

__all__ = ["spin_until_stopped"]


def spin_until_stopped(node: Node) -> int:
    """Spin ``node`` until it is interrupted; destroy it and shut rclpy down. Returns 0,
    the exit status of a process that was stopped as asked. A callback that was running
    when the signal shut the context down fails on the dead context (RCLError: "publisher's
    context is invalid"); that is the stop, not an error."""
    try:
        if node.context.ok():  # a stop while the node was being built: nothing to spin
            rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RuntimeError:  # rclpy's RCLError is one
        if node.context.ok():
            raise
    finally:
        try:
            node.destroy_node()
        except RuntimeError:  # entities of a context already gone
            pass
        rclpy.try_shutdown()
    return 0
