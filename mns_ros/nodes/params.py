"""A node's parameters from the graph declaration (mns_ros.graph.Param): declared
read-only with their range in the ROS descriptor, then checked; a value the node cannot
start with is a :class:`ParameterError` naming the parameter and what is allowed."""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping, Sequence
from types import SimpleNamespace
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException

from ..graph import Param
from ..paths import resolve_run_dir
from .errors import ParameterError

__all__ = ["Check", "check_run_dir", "declare", "descriptor"]

Check = Callable[[Any], "str | None"]  # what is wrong with a value, or None


def descriptor(p: Param) -> ParameterDescriptor:
    d = ParameterDescriptor(description=p.description, read_only=True)
    if p.range is not None and isinstance(p.default, bool):
        raise TypeError(f"parameter {p.name}: a bool has no range")
    if p.range is not None and isinstance(p.default, int):
        lo, hi = (int(v) for v in p.range)
        d.integer_range = [IntegerRange(from_value=lo, to_value=hi, step=1)]
    elif p.range is not None:
        lo, hi = (float(v) for v in p.range)
        d.floating_point_range = [FloatingPointRange(from_value=lo, to_value=hi, step=0.0)]
    if p.choices:
        d.additional_constraints = "one of: " + ", ".join(p.choices)
    return d


def check_run_dir(value: str) -> str | None:
    path = resolve_run_dir(value)
    if os.path.isdir(path):
        return None
    what = f"the shipped run {path} is not there" if not value else f"no such directory {path}"
    return (
        f"{what}; allowed: a run directory made by `mns train --out DIR` (empty: the shipped run)"
    )


def declare(
    node,
    params: Sequence[Param],
    defaults: Mapping[str, Any] | None = None,
    checks: Mapping[str, Check] | None = None,
) -> SimpleNamespace:
    """Declare every parameter on ``node`` (``defaults`` replace the declared defaults),
    check range, choices and ``checks``; their values as attributes."""
    defaults = dict(defaults or {})
    checks = {"run_dir": check_run_dir, **(checks or {})}
    values = {}
    for p in params:
        default = defaults.get(p.name, p.default)
        try:
            value = node.declare_parameter(p.name, default, descriptor(p)).value
        except InvalidParameterTypeException as exc:
            raise ParameterError(
                f"parameter '{p.name}' must be {_type_name(p.default)} ({p.allowed()}); "
                f"{str(exc).split(':')[0]}"
            ) from None
        except InvalidParameterValueException:
            raise ParameterError(
                f"parameter '{p.name}' is out of range: allowed {p.allowed()}"
            ) from None
        problem = None
        if p.choices and value not in p.choices:
            problem = f"allowed {p.allowed()}"
        elif p.name in checks:
            problem = checks[p.name](value)
        if problem:
            raise ParameterError(f"parameter '{p.name}' = {value!r}: {problem}")
        values[p.name] = value
    return SimpleNamespace(**values)


def _type_name(value: Any) -> str:
    names = {
        bool: "true or false",
        int: "an integer",
        float: "a floating-point number (e.g. 1.0)",
        str: "a string",
    }
    return names.get(type(value), type(value).__name__)
