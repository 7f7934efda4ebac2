"""Message introspection without ros2cli (no wheel of it exists): resolve a type string to
its class, print a message as ``ros2 topic echo`` does (rosidl_runtime_py's YAML where it
is importable, the same output from here otherwise), and fill a message from YAML data."""

from __future__ import annotations

import array
import importlib
import re
import sys
from typing import Any

import numpy as np
import yaml
from rosidl_parser import definition as rosidl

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


class _Fields(dict):
    """A message's fields in declaration order. Dumped as rosidl_runtime_py dumps its
    OrderedDict: a mapping node without a style of its own, so it is block style except
    inside a flow collection, whatever ``flow_style`` says."""


def _type_name(t: Any) -> str:
    if isinstance(t, rosidl.BasicType):
        return t.typename
    if isinstance(t, rosidl.AbstractString):
        return "string"
    if isinstance(t, rosidl.AbstractWString):
        return "wstring"
    if isinstance(t, rosidl.NamedType):
        return t.name
    if isinstance(t, rosidl.NamespacedType):
        return "/".join(t.namespaced_name())
    return "unknown"


def _sequence_summary(value: Any, t: Any) -> str:
    """What ``--no-arr`` prints for an array or sequence field."""
    inner = _type_name(t.value_type) if hasattr(t, "value_type") else "unknown"
    if isinstance(t, rosidl.Array):
        return f"<array type: {inner}[{t.size}]>"
    if isinstance(t, rosidl.BoundedSequence):
        return f"<sequence type: {inner}[{t.maximum_size}], length: {len(value)}>"
    if isinstance(t, rosidl.UnboundedSequence):
        return f"<sequence type: {inner}, length: {len(value)}>"
    return "unknown"


def message_to_data(
    msg: Any, truncate_length: int | None = None, no_arr: bool = False, no_str: bool = False
) -> Any:
    """Plain data for a message, field for field what rosidl_runtime_py's
    ``message_to_ordereddict`` gives (ros2 topic echo): ``byte`` values as strings of
    their characters, sequences and strings longer than ``truncate_length`` cut and ended
    by '...', ``no_arr``/``no_str`` replace them by a description."""

    def cut(n: int) -> bool:
        return truncate_length is not None and n > truncate_length

    def convert(value: Any, t: Any = None) -> Any:
        if isinstance(value, bytes):
            text = "".join(chr(c) for c in value)
            return text[:truncate_length] + "..." if cut(len(value)) else text
        if isinstance(value, str):
            if no_str:
                return f"<string length: <{len(value)}>>"
            return value[:truncate_length] + "..." if cut(len(value)) else value
        if isinstance(value, (list, tuple, array.array, np.ndarray)):
            if no_arr and t is not None:
                return _sequence_summary(value, t)
            items = [convert(v) for v in (value[:truncate_length] if cut(len(value)) else value)]
            items += ["..."] if cut(len(value)) else []
            return tuple(items) if isinstance(value, tuple) else items
        if isinstance(value, np.number):
            return value.item()
        if isinstance(value, (bool, float, int)):
            return value
        return _Fields(
            (name, convert(getattr(value, name, None), ftype))
            for name, ftype in zip(value.get_fields_and_field_types(), value.SLOT_TYPES)
        )

    return convert(msg)


class _Dumper(yaml.Dumper):
    """PyYAML's default dumper (what ``yaml.dump`` uses in rosidl_runtime_py)."""


def _represent_fields(dumper: yaml.Dumper, data: _Fields) -> yaml.Node:
    pairs = [(dumper.represent_data(k), dumper.represent_data(v)) for k, v in data.items()]
    return yaml.MappingNode("tag:yaml.org,2002:map", pairs)


_Dumper.add_representer(_Fields, _represent_fields)


def rosidl_message_to_yaml():
    """rosidl_runtime_py's message_to_yaml where it is importable (every ROS install)."""
    try:
        from rosidl_runtime_py import message_to_yaml as ros  # noqa: PLC0415 - optional
    except ImportError:
        return None
    return ros


def message_to_yaml(
    msg: Any,
    truncate_length: int | None = None,
    no_arr: bool = False,
    no_str: bool = False,
    flow_style: bool = False,
    use_ros: bool = True,
) -> str:
    """One message as YAML, exactly as ``ros2 topic echo`` prints it (without the '---'):
    rosidl_runtime_py's where it is importable (``use_ros``), else the same from here."""
    ros = rosidl_message_to_yaml() if use_ros else None
    if ros is not None:
        return ros(
            msg,
            truncate_length=truncate_length,
            no_arr=no_arr,
            no_str=no_str,
            flow_style=flow_style,
        )
    return yaml.dump(
        message_to_data(msg, truncate_length, no_arr, no_str),
        Dumper=_Dumper,
        allow_unicode=True,
        width=sys.maxsize,
        default_flow_style=flow_style,
    )


def select_field(msg: Any, field: str | None) -> Any:
    """``--field a.b``: the sub-field of a message; ValueError naming the field otherwise."""
    if field is None:
        return msg
    parts = [p for p in field.split(".") if p]
    if not parts:
        raise ValueError(f"invalid field {field!r}: expected names separated by '.'")
    value = msg
    for part in parts:
        if not _is_message(value) or part not in value.get_fields_and_field_types():
            raise ValueError(f"invalid field {field!r}: {type(value).__name__} has no {part!r}")
        value = getattr(value, part)
    return value


def echo_text(msg: Any, field: str | None = None, **options: Any) -> str:
    """What ``ros2 topic echo [--field F]`` prints for one message, '---' line included: a
    message (or message field) as YAML, any other field as Python prints it."""
    value = select_field(msg, field)
    if not _is_message(value):
        return f"{value}\n---\n"
    return message_to_yaml(value, **options) + "---\n"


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
