"""A ROS 2 parameters file checked against the graph declaration (``mns_ros.graph``)
before any node reads it: every section must name a node of the graph (``NODE``,
``/NODE``, ``/ns/NODE``, ``/**/NODE``, nested namespace keys, wildcards) and hold
``ros__parameters``; every parameter must be one the node declares, of its type, in its
range. Whatever is wrong is :class:`ParamsFileError`, one line naming the file and each
problem."""

from __future__ import annotations

import fnmatch
from pathlib import Path
from typing import Any

import yaml

from .graph import GRAPH, NodeSpec, Param

__all__ = [
    "STANDARD_PARAMS",
    "ParamsFileError",
    "check_params_argv",
    "check_params_file",
    "check_params_text",
]

# Parameters rclpy declares on every node.
STANDARD_PARAMS = ("use_sim_time", "start_type_description_service")
_PARAMS = "ros__parameters"


class ParamsFileError(ValueError):
    """A parameters file that no node of the graph may start with."""


def check_params_file(path: str | Path) -> dict:
    """The file's YAML, checked (see the module); ParamsFileError otherwise."""
    try:
        text = Path(path).read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise ParamsFileError(f"parameters file {path}: cannot read it ({exc})") from None
    return check_params_text(text, str(path))


def check_params_argv(argv) -> None:
    """Check every ``--params-file`` of a node's command line (its ``--ros-args``)."""
    argv = list(argv)
    for flag, value in zip(argv, argv[1:]):
        if flag == "--params-file":
            check_params_file(value)


def check_params_text(text: str, name: str = "<params>") -> dict:
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        what = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ParamsFileError(f"parameters file {name}: not valid YAML: {what}{where}") from None
    if data is None:
        raise ParamsFileError(f"parameters file {name} is empty")
    if not isinstance(data, dict):
        raise ParamsFileError(
            f"parameters file {name}: the top level must be a mapping of node names to "
            f"sections with ros__parameters, not a {_kind(data)}"
        )
    problems: list[str] = []
    _walk(data, [], problems)
    if problems:
        raise ParamsFileError(f"parameters file {name}: {'; '.join(problems)}")
    return data


def _kind(value: Any) -> str:
    return {list: "list", str: "string", int: "number", float: "number", bool: "boolean"}.get(
        type(value), type(value).__name__
    )


def _walk(mapping: dict, keys: list[str], problems: list[str]) -> None:
    """Sections under ``keys`` (namespace and node keys, as rcl reads them)."""
    for key, value in mapping.items():
        here = [*keys, str(key)]
        if key == _PARAMS:
            _section("/".join(keys), value, problems)
        elif not isinstance(value, dict):
            problems.append(
                f"section '{'/'.join(here)}' is a {_kind(value) if value is not None else 'null'}"
                f", not a mapping with ros__parameters"
            )
        elif not _has_params(value):
            problems.append(f"section '{'/'.join(here)}' has no ros__parameters")
        else:
            _walk(value, here, problems)


def _has_params(mapping: dict) -> bool:
    return _PARAMS in mapping or any(
        isinstance(v, dict) and _has_params(v) for v in mapping.values()
    )


def _nodes_of(section: str) -> list[NodeSpec]:
    """The graph's nodes a section's key applies to (its last part, globs allowed)."""
    last = section.rstrip("/").rsplit("/", 1)[-1] or "**"
    if last in ("*", "**"):
        return list(GRAPH)
    return [s for s in GRAPH if fnmatch.fnmatchcase(s.name, last)]


def _flat(params: dict, prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in params.items():
        name = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flat(v, name + "."))
        else:
            out[name] = v
    return out


def _section(section: str, params: Any, problems: list[str]) -> None:
    shown = section or "(top level)"
    nodes = _nodes_of(section)
    if not nodes:
        problems.append(
            f"unknown node section '{shown}' (the graph's nodes: "
            f"{', '.join(s.name for s in GRAPH)})"
        )
        return
    if params is None:
        return
    if not isinstance(params, dict):
        problems.append(f"section '{shown}': ros__parameters is a {_kind(params)}, not a mapping")
        return
    for name, value in _flat(params).items():
        if name in STANDARD_PARAMS or name.startswith("qos_overrides."):
            continue
        declared = [p for s in nodes for p in s.params if p.name == name]
        if not declared:
            known = sorted({p.name for s in nodes for p in s.params})
            which = f"node {nodes[0].name}" if len(nodes) == 1 else "any node it names"
            problems.append(
                f"unknown parameter '{name}' in section '{shown}' (not one of {which}: "
                f"{', '.join(known)})"
            )
            continue
        problem = _value_problem(declared[0], value)
        if problem:
            problems.append(f"section '{shown}': parameter '{name}' = {value!r}: {problem}")


def _value_problem(p: Param, value: Any) -> str | None:
    """What is wrong with ``value`` for ``p``, as the node would refuse it."""
    want = type(p.default)
    if want is bool:
        ok = isinstance(value, bool)
    elif want is int:
        ok = isinstance(value, int) and not isinstance(value, bool)
    elif want is float:
        ok = isinstance(value, float)
    else:
        ok = isinstance(value, want)
    if not ok:
        names = {
            bool: "true or false",
            int: "an integer",
            float: "a floating-point number (e.g. 1.0)",
            str: "a string (quote it)",
        }
        return f"must be {names.get(want, want.__name__)}"
    if p.range is not None and not p.range[0] <= value <= p.range[1]:
        return f"out of range, allowed {p.allowed()}"
    if p.choices and value not in p.choices:
        return f"allowed {p.allowed()}"
    return None
