"""Message definitions for bags: the text and RIHS01 type hash that a rosbag2 file stores
per topic, from the ``.msg`` files the running system was built from.

Lookup order for a type ``pkg/msg/Name``:
1. ``mns_msgs``: the installed ``share/mns_msgs/msg`` (what the rclpy classes were generated
   from; found on ``AMENT_PREFIX_PATH`` and in this interpreter's prefix), else the source
   checkout's ``msg_defs/msg``;
2. any other package: ``share/<pkg>/msg/<Name>.msg`` under the same prefixes;
3. the ``rosbags`` built-in store of ROS 2 kilted (the distribution of the pinned wheels).
Dependencies are resolved the same way, recursively. rosbags computes the hash from the
parsed definition; it equals rosidl's (``share/<pkg>/msg/<Name>.json``), which the tests check.
No rclpy here: bags can be inspected where ROS itself is not importable."""

from __future__ import annotations

import json
import os
import re
import sys
from functools import lru_cache
from pathlib import Path

from rosbags.interfaces import Nodetype
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

from ..ros.introspect import UnknownTypeError

MNS_MSGS = "mns_msgs"
_SOURCE_MSG_DIR = Path(__file__).resolve().parents[2] / "msg_defs" / "msg"
_TYPE_RE = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)/(?:msg/)?([A-Z][A-Za-z0-9_]*)$")


def normalise(type_name: str) -> str:
    """'pkg/Name' or 'pkg/msg/Name' -> 'pkg/msg/Name'; UnknownTypeError otherwise."""
    m = _TYPE_RE.match(type_name.strip())
    if not m:
        raise UnknownTypeError(f"'{type_name}' is not a message type name of the form pkg/msg/Name")
    return f"{m[1]}/msg/{m[2]}"


def prefixes() -> list[Path]:
    """Install prefixes to search, as ament does: AMENT_PREFIX_PATH, then this interpreter's."""
    out: list[Path] = []
    for entry in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) + [sys.prefix]:
        if entry and Path(entry) not in out:
            out.append(Path(entry))
    return out


def package_msg_dirs(package: str) -> list[Path]:
    """Directories holding ``package``'s .msg files, installed ones first."""
    dirs = [p / "share" / package / "msg" for p in prefixes()]
    if package == MNS_MSGS:
        dirs.append(_SOURCE_MSG_DIR)
    return [d for d in dirs if d.is_dir()]


def mns_msgs_dir() -> Path:
    """The directory whose .msg files define mns_msgs here (installed, else source)."""
    for d in package_msg_dirs(MNS_MSGS):
        if any(d.glob("*.msg")):
            return d
    raise UnknownTypeError(
        f"no mns_msgs message definitions found (looked in share/{MNS_MSGS}/msg "
        f"under {', '.join(map(str, prefixes()))} and in {_SOURCE_MSG_DIR})"
    )


def _msg_file(type_name: str) -> Path | None:
    pkg, _, name = type_name.split("/")
    if pkg == MNS_MSGS:
        path = mns_msgs_dir() / f"{name}.msg"
        return path if path.is_file() else None
    for d in package_msg_dirs(pkg):
        if (d / f"{name}.msg").is_file():
            return d / f"{name}.msg"
    return None


def rosidl_hash(type_name: str) -> str | None:
    """The RIHS01 hash rosidl generated for an installed type (its .json), if present."""
    type_name = normalise(type_name)
    pkg, _, name = type_name.split("/")
    for p in prefixes():
        path = p / "share" / pkg / "msg" / f"{name}.json"
        if path.is_file():
            for entry in json.loads(path.read_text()).get("type_hashes", []):
                if entry.get("type_name") == type_name:
                    return entry.get("hash_string")
    return None


def _referenced(fields) -> set[str]:
    """Message types named by the fields of one parsed definition."""
    out: set[str] = set()
    for _, desc in fields:
        kind, rest = desc
        if kind in (Nodetype.ARRAY, Nodetype.SEQUENCE):
            kind, rest = rest[0]
        if kind == Nodetype.NAME:
            out.add(rest)
    return out


class TypeRegistry:
    """A rosbags type store filled on demand with the definitions this system uses."""

    def __init__(self) -> None:
        self.store: Typestore = get_typestore(Stores.EMPTY)
        self._builtin: Typestore = get_typestore(Stores.ROS2_KILTED)
        self.sources: dict[str, str] = {}  # type -> where its definition came from

    def ensure(self, type_name: str) -> str:
        """Make ``type_name`` (and what it uses) known; returns its normalised name.
        Raises UnknownTypeError naming the type if no definition exists here."""
        type_name = normalise(type_name)
        self._ensure(type_name, [])
        return type_name

    def _ensure(self, type_name: str, chain: list[str]) -> None:
        if type_name in self.store.fielddefs:
            return
        if type_name in chain:
            raise UnknownTypeError(f"type '{type_name}' refers to itself ({' -> '.join(chain)})")
        path = _msg_file(type_name)
        if path is not None:
            try:
                typs = get_types_from_msg(path.read_text(), type_name)
            except Exception as exc:
                raise UnknownTypeError(f"type '{type_name}': cannot parse {path}: {exc}") from None
            source = str(path)
        elif type_name in self._builtin.fielddefs:
            typs = {type_name: self._builtin.fielddefs[type_name]}
            source = "rosbags built-in store (ros2_kilted)"
        else:
            where = "the source msg_defs/msg and " if type_name.startswith(MNS_MSGS + "/") else ""
            raise UnknownTypeError(
                f"no definition of message type '{type_name}' here (looked in {where}"
                f"share/<pkg>/msg under {', '.join(map(str, prefixes()))} and in rosbags' "
                f"ros2_kilted store)" + (f", needed by {chain[-1]}" if chain else "")
            )
        for dep in sorted(_referenced(typs[type_name][1])):
            self._ensure(dep, chain + [type_name])
        self.store.register(typs)
        self.sources[type_name] = source

    def definition(self, type_name: str) -> tuple[str, str]:
        """(message definition text as rosbag2 stores it, RIHS01 hash) of a type."""
        type_name = self.ensure(type_name)
        msgdef, _ = self.store.generate_msgdef(type_name, ros_version=2)
        return msgdef, self.store.hash_rihs01(type_name)

    def hash(self, type_name: str) -> str:
        return self.definition(type_name)[1]


@lru_cache(maxsize=1)
def registry() -> TypeRegistry:
    """The process-wide registry (definitions do not change while a process runs)."""
    return TypeRegistry()


def mns_msg_types() -> list[str]:
    """Every message type of mns_msgs, by its .msg files."""
    return sorted(f"{MNS_MSGS}/msg/{p.stem}" for p in mns_msgs_dir().glob("*.msg"))


def digest_of(type_name: str, msgdef: str) -> str:
    """The RIHS01 hash of a definition as a bag stores it (the type's .msg text followed by
    its dependencies, as rosbag2 concatenates them); '' if it cannot be parsed."""
    try:
        store = get_typestore(Stores.EMPTY)
        store.register(get_types_from_msg(msgdef, type_name))
        return store.hash_rihs01(type_name)
    except Exception:
        return ""
