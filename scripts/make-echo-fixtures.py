#!/usr/bin/env python3
"""Record what the real rosidl_runtime_py prints (ros2 topic echo's YAML) for the echo
samples of every message type of the graph, into test/fixtures/echo/expected.json;
test/test_echo.py compares `mns topic echo` with it where rosidl_runtime_py is absent.

Run once, with rosidl_runtime_py importable (a ROS install, or its sources on PYTHONPATH:
PYTHONPATH=SRC/rosidl_runtime_py .venv/bin/python scripts/make-echo-fixtures.py)."""

from __future__ import annotations

import json
import os
import sys
import xml.etree.ElementTree as ET
from importlib import metadata
from pathlib import Path

from mns_ros.graph import TOPICS
from mns_ros.ros.introspect import echo_text
from mns_ros.ros.samples import ECHO_FIELDS, ECHO_OPTIONS, echo_sample

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "test" / "fixtures" / "echo" / "expected.json"


def version(module) -> str:
    try:
        return metadata.version("rosidl_runtime_py")
    except metadata.PackageNotFoundError:
        xml = Path(module.__file__).resolve().parents[1] / "package.xml"  # a source tree
        return ET.parse(xml).getroot().findtext("version") if xml.exists() else "unknown"


def main() -> int:
    try:
        import rosidl_runtime_py  # noqa: PLC0415 - what this script needs, checked
    except ImportError:
        print("make-echo-fixtures: rosidl_runtime_py is not importable", file=sys.stderr)
        return 2

    cases = {}
    for type_name in sorted({t.type for t in TOPICS.values()}):
        msg = echo_sample(type_name)
        for option, kwargs in ECHO_OPTIONS.items():
            cases[f"{type_name} {option}"] = echo_text(msg, **kwargs, use_ros=True)
    for type_name, field in ECHO_FIELDS:
        cases[f"{type_name} --field {field}"] = echo_text(
            echo_sample(type_name), field, truncate_length=128, use_ros=True
        )
    doc = {"rosidl_runtime_py": version(rosidl_runtime_py), "cases": cases}
    os.makedirs(OUT.parent, exist_ok=True)
    OUT.write_text(json.dumps(doc, indent=1, ensure_ascii=False, sort_keys=True) + "\n")
    print(f"{len(cases)} cases from rosidl_runtime_py {doc['rosidl_runtime_py']} -> {OUT}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
