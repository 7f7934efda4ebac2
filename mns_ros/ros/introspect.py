"""Message introspection without ros2cli or rosidl_runtime_py (neither ships as a wheel):
resolve a type string to its class, dump a message as ros2cli-style YAML, and choose a
subscription QoS compatible with a topic's publishers."""

from __future__ import annotations

import array
import importlib
import math
import re
from typing import Any

import numpy as np
import yaml

_TYPE_RE = re.compile(
    r"^(?P<pkg>[A-Za-z_][A-Za-z0-9_]*)/(?:(?P<kind>msg|srv|action)/)?(?P<name>[A-Z][A-Za-z0-9_]*)$"
)


class UnknownTypeError(ValueError):
    """A type string that does not name an importable ROS interface."""


def import_type(type_name: str) -> type:
    """Return the Python class for 'pkg/msg/Name' (or 'pkg/Name')."""
    m = _TYPE_RE.match(type_name.strip())
    if not m:
        raise UnknownTypeError(f"'{type_name}' is not a ROS type name of the form pkg/msg/Name")
    pkg, kind, name = m["pkg"], m["kind"] or "msg", m["name"]
    try:
        module = importlib.import_module(f"{pkg}.{kind}")
    except ImportError:
        raise UnknownTypeError(
            f"type '{type_name}': package '{pkg}' has no Python {kind} module "
            f"(is it built and installed?)"
        ) from None
    try:
        return getattr(module, name)
    except AttributeError:
        raise UnknownTypeError(f"type '{type_name}': '{pkg}.{kind}' has no '{name}'") from None


def type_string(msg_class: type) -> str:
    """'pkg/msg/Name' for a message class (inverse of :func:`import_type`)."""
    pkg = msg_class.__module__.split(".")[0]
    return f"{pkg}/msg/{msg_class.__name__}"


def _is_message(value: Any) -> bool:
    return hasattr(value, "get_fields_and_field_types")


def message_to_data(
    msg: Any, truncate_length: int | None = 128, no_arr: bool = False, no_str: bool = False
) -> Any:
    """Plain dicts/lists/scalars for a message, as ros2cli's ``message_to_ordereddict``:
    sequences longer than ``truncate_length`` end in '...'; ``no_arr`` replaces sequences by
    a one-line description of their length."""

    def convert(value: Any, field_type: str = "") -> Any:
        if _is_message(value):
            return {
                name: convert(getattr(value, name), ftype)
                for name, ftype in value.get_fields_and_field_types().items()
            }
        if isinstance(value, (list, tuple, array.array, np.ndarray, bytes)):
            items = value.tolist() if isinstance(value, np.ndarray) else list(value)
            if no_arr:
                return f"<sequence type: {field_type or 'unknown'}, length: {len(items)}>"
            shown = items if truncate_length is None else items[:truncate_length]
            out = [convert(v) for v in shown]
            if truncate_length is not None and len(items) > truncate_length:
                out.append("...")
            return out
        if isinstance(value, str):
            if no_str:
                return f"<string length: {len(value)}>"
            if truncate_length is not None and len(value) > truncate_length:
                return value[:truncate_length] + "..."
            return value
        if isinstance(value, (np.floating, float)):
            return float(value)
        if isinstance(value, (np.integer,)):
            return int(value)
        return value

    return convert(msg)


class _Dumper(yaml.SafeDumper):
    """YAML as ros2 topic echo prints it: block style, insertion order, .nan/.inf floats."""


def _represent_float(dumper: yaml.SafeDumper, value: float) -> yaml.Node:
    if math.isnan(value):
        return dumper.represent_scalar("tag:yaml.org,2002:float", ".nan")
    if math.isinf(value):
        return dumper.represent_scalar("tag:yaml.org,2002:float", ".inf" if value > 0 else "-.inf")
    return dumper.represent_scalar("tag:yaml.org,2002:float", repr(value))


_Dumper.add_representer(float, _represent_float)


def message_to_yaml(msg: Any, **kwargs: Any) -> str:
    """A YAML document for one message (without the '---' separator)."""
    return yaml.dump(
        message_to_data(msg, **kwargs),
        Dumper=_Dumper,
        sort_keys=False,
        default_flow_style=False,
        width=2**31,
        allow_unicode=True,
    )


def _element_type(field_type: str) -> str | None:
    """For a field type such as 'sequence<geometry_msgs/Point>' or 'geometry_msgs/Point[3]',
    the element's message type, or None for primitive elements."""
    inner = field_type
    if inner.startswith("sequence<"):
        inner = inner[len("sequence<") :].rstrip(">").split(",")[0]
    inner = inner.split("[")[0]
    return inner if "/" in inner else None


# The integer types of ROS interfaces and their ranges (inclusive).
INT_RANGES = {
    **{f"int{b}": (-(2 ** (b - 1)), 2 ** (b - 1) - 1) for b in (8, 16, 32, 64)},
    **{f"uint{b}": (0, 2**b - 1) for b in (8, 16, 32, 64)},
}


def _primitive(field_type: str) -> str:
    """'uint16' for 'uint16', 'sequence<uint16>', 'sequence<uint16, 5>' or 'uint16[4]'."""
    inner = field_type
    if inner.startswith("sequence<"):
        inner = inner[len("sequence<") :].rstrip(">").split(",")[0]
    return inner.split("[")[0].strip()


def check_integers(field_type: str, value: Any, field_path: str) -> None:
    """ValueError naming the field when ``value`` (or an element of it) is not an integer
    within the range of the field's ROS integer type; nothing for other types. rclpy's own
    checks are off by default: -1 for a uint32 fails in C, 2**40 wraps silently."""
    kind = _primitive(field_type)
    if kind not in INT_RANGES:
        return
    lo, hi = INT_RANGES[kind]
    items = value if isinstance(value, (list, tuple)) and kind != field_type else [value]
    for i, v in enumerate(items):
        where = field_path if items is not value else f"{field_path}[{i}]"
        if isinstance(v, bool) or not isinstance(v, int):
            raise ValueError(f"{where}: {v!r} is not an integer ({kind})")
        if not lo <= v <= hi:
            raise ValueError(f"{where}: {v} is out of range for {kind} ({lo} .. {hi})")


def set_fields(msg: Any, values: Any, path: str = "") -> None:
    """Fill ``msg`` from plain data (as parsed from YAML), recursing into nested messages.
    Raises ValueError naming the field that does not fit."""
    where = path or type(msg).__name__
    if not isinstance(values, dict):
        raise ValueError(f"{where}: expected a mapping of field names, got {values!r}")
    fields = msg.get_fields_and_field_types()
    for name, value in values.items():
        if name not in fields:
            raise ValueError(f"{where} has no field '{name}' (fields: {', '.join(fields)})")
        field_path = f"{where}.{name}"
        current = getattr(msg, name)
        element = _element_type(fields[name])
        try:
            if _is_message(current):
                set_fields(current, value, field_path)
                continue
            if element is not None:
                if not isinstance(value, list):
                    raise ValueError(f"{field_path}: expected a list, got {value!r}")
                cls = import_type(element)
                items = []
                for i, item in enumerate(value):
                    child = cls()
                    set_fields(child, item, f"{field_path}[{i}]")
                    items.append(child)
                value = items
            else:
                check_integers(fields[name], value, field_path)
            setattr(msg, name, value)
        except AssertionError as exc:  # the generated setters check types with assert
            raise ValueError(
                f"{field_path}: {value!r} does not fit type {fields[name]}"
                + (f" ({exc})" if str(exc) else "")
            ) from None
