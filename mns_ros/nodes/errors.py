"""What stops a message or a node (pure Python). A callback turns :class:`BadMessage` into
a counted drop (``MnsNode.parse``); ``ParameterError`` and ``StartupError`` stop a node at
start-up with one line (``mns_ros.nodes.node.run``)."""

from __future__ import annotations

__all__ = ["BadMessage", "ParameterError", "StartupError"]


class BadMessage(ValueError):
    """An input the node cannot use: ``cause`` is the counter's name on /diagnostics, the
    message names the field, what was expected and what came."""

    def __init__(self, cause: str, detail: str):
        super().__init__(detail)
        self.cause = cause


class ParameterError(ValueError):
    """A parameter value the node cannot start with."""


class StartupError(RuntimeError):
    """Anything else that stops a node at start-up (e.g. a missing or damaged model file)."""
