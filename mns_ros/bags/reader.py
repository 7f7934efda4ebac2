"""Opening and reading rosbag2 bags: finished ones through ``rosbags``, unfinished ones
(a recorder that was killed left no metadata.yaml) by salvaging their storage files.

- :func:`open_bag` -> :class:`Bag` (topics, types, counts, time range, status);
- :meth:`Bag.raw` / :func:`read_raw`: (topic, type, timestamp, CDR bytes) in time order;
- :func:`read_messages`: the same, deserialised into the installed rclpy classes.

Every problem with a bag (missing, not a bag, damaged metadata, truncated or damaged
storage file, unknown type) raises :class:`BagError`, one line naming the bag and the
problem. A finished bag whose storage file is damaged is an error, with the hint that
``mns bag recover`` salvages it; an unfinished one is read as far as it is complete."""

from __future__ import annotations

import sqlite3
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

from rclpy.serialization import deserialize_message
from rosbags.interfaces import MessageDefinitionFormat, Qos
from rosbags.rosbag2 import Reader, ReaderError
from rosbags.rosbag2.metadata import parse_qos
from ruamel.yaml import YAML

from ..ros.introspect import import_type
from . import mcap_salvage, sqlite_salvage
from .types import UnknownTypeError, digest_of, registry

STORAGE_SUFFIXES = {".mcap": "mcap", ".db3": "sqlite3"}


class BagError(ValueError):
    """A bag that is missing, damaged or cannot be read as asked; the message is one line."""


@dataclass(frozen=True)
class TopicInfo:
    name: str
    type: str
    count: int
    offered_qos: tuple[Qos, ...] = ()
    digest: str = ""  # RIHS01 type hash as the bag records it
    msgdef: str = ""  # the message definition stored in the bag
    msgdef_encoding: str = ""  # 'ros2msg' or 'ros2idl' ('' when the bag has none)
    serialization_format: str = "cdr"


class RawMessage(NamedTuple):
    topic: str
    type: str
    timestamp: int  # ns, when the recorder received it
    data: bytes  # CDR, as on the wire


class BagMessage(NamedTuple):
    topic: str
    type: str
    timestamp: int
    message: object  # an instance of the installed rclpy class


@dataclass
class Bag:
    """An opened bag's summary. ``finished`` is False for an unfinished recording (no
    metadata.yaml), read as far as its storage is complete; ``note`` says how far."""

    path: Path
    storage: str
    files: list[Path]
    finished: bool
    topics: dict[str, TopicInfo]
    message_count: int
    start_ns: int | None  # first message (None if the bag is empty)
    end_ns: int | None  # last message
    ros_distro: str | None = None
    note: str | None = None
    _mode: str = "rosbags"  # how to read messages: rosbags | salvage
    _salvage: dict | None = None  # per MCAP file: (topic per channel id)

    @property
    def duration_ns(self) -> int:
        return 0 if self.start_ns is None else self.end_ns - self.start_ns

    @property
    def size_bytes(self) -> int:
        return sum(f.stat().st_size for f in self.files if f.exists())

    def select(self, topics: Iterable[str] | None) -> list[str]:
        """The named topics (all when None), checked against the bag."""
        if topics is None:
            return list(self.topics)
        wanted = list(dict.fromkeys(topics))
        missing = [t for t in wanted if t not in self.topics]
        if missing:
            raise BagError(
                f"bag '{self.path}' has no topic {', '.join(repr(t) for t in missing)} "
                f"(its topics: {', '.join(self.topics) or 'none'})"
            )
        return wanted

    def raw(self, topics: Iterable[str] | None = None) -> Iterator[RawMessage]:
        """Messages of ``topics`` (default: all) in receive-time order, as CDR bytes."""
        selected = set(self.select(topics))
        if not selected:
            return
        try:
            if self._mode == "sqlite_salvage":
                for rows in self._salvage.values():
                    ids = {i for i, r in rows.topics.items() if r["name"] in selected}
                    for tid, t, data in rows.messages(ids):
                        name = rows.topics[tid]["name"]
                        yield RawMessage(name, self.topics[name].type, t, data)
                return
            if self._mode == "salvage":
                for f, channels in self._salvage.items():
                    ids = {cid for cid, topic in channels.items() if topic in selected}
                    for m in mcap_salvage.messages(f, ids):
                        topic = channels[m.channel_id]
                        yield RawMessage(topic, self.topics[topic].type, m.log_time, bytes(m.data))
                return
            for f in self.files if self.storage == "sqlite3" and not self.finished else [self.path]:
                with Reader(f) as reader:
                    conns = [c for c in reader.connections if c.topic in selected]
                    if not conns:
                        continue
                    for conn, t, data in reader.messages(connections=conns):
                        yield RawMessage(conn.topic, conn.msgtype, t, bytes(data))
        except BagError:
            raise
        except Exception as exc:
            raise BagError(
                f"bag '{self.path}' is damaged: {_reason(exc)}" + _recover_hint(self.path)
            ) from None


def _reason(exc: BaseException) -> str:
    text = str(exc).strip().rstrip(".") or type(exc).__name__
    return " ".join(text.split())


def _recover_hint(path: Path) -> str:
    """What ``mns bag recover`` would make of the bag: the hint only when it works."""
    try:
        n = open_bag(path, salvage=True).message_count
    except BagError:
        n = 0
    if not n:
        return "; nothing in it can be salvaged"
    return f"; 'mns bag recover {path}' salvages its {n} readable messages"


def _storage_files(directory: Path) -> list[Path]:
    files = [p for p in directory.iterdir() if p.suffix in STORAGE_SUFFIXES and p.is_file()]

    def index(p: Path):  # bag_0.mcap, bag_1.mcap, ... in split order
        tail = p.stem.rsplit("_", 1)[-1]
        return (int(tail) if tail.isdigit() else -1, p.name)

    return sorted(files, key=index)


def open_bag(path: str | Path, salvage: bool = False) -> Bag:
    """Open a bag directory (or one .mcap/.db3 file). With ``salvage``, metadata.yaml is
    ignored and the storage files are read as far as they are complete."""
    path = Path(path)
    if not path.exists():
        raise BagError(f"bag '{path}' does not exist")
    if path.is_file():
        if path.suffix not in STORAGE_SUFFIXES:
            raise BagError(
                f"'{path}' is not a rosbag2 bag (a directory with metadata.yaml, "
                f"or a .mcap or .db3 file)"
            )
        if (path.parent / "metadata.yaml").is_file() and not salvage:
            return _open_finished(path.parent)
        return _open_storage_files(path, [path], salvage)
    if (path / "metadata.yaml").is_file() and not salvage:
        return _open_finished(path)
    files = _storage_files(path)
    if not files:
        raise BagError(f"'{path}' is not a rosbag2 bag: no metadata.yaml and no .mcap or .db3 file")
    return _open_storage_files(path, files, salvage)


def _topic_infos(connections) -> dict[str, TopicInfo]:
    topics: dict[str, TopicInfo] = {}
    for c in connections:
        enc = {MessageDefinitionFormat.MSG: "ros2msg", MessageDefinitionFormat.IDL: "ros2idl"}.get(
            c.msgdef.format, ""
        )
        old = topics.get(c.topic)
        if old is not None and old.type != c.msgtype:
            raise BagError(f"topic '{c.topic}' has two types in the bag ({old.type}, {c.msgtype})")
        qos = tuple(getattr(c.ext, "offered_qos_profiles", ()) or ())
        topics[c.topic] = TopicInfo(
            c.topic,
            c.msgtype,
            c.msgcount + (old.count if old else 0),
            (old.offered_qos if old else ()) + qos,
            c.digest or (old.digest if old else ""),
            c.msgdef.data or (old.msgdef if old else ""),
            enc or (old.msgdef_encoding if old else ""),
            getattr(c.ext, "serialization_format", "cdr"),
        )
    return topics


def _open_finished(path: Path) -> Bag:
    try:
        with Reader(path) as reader:
            topics = _topic_infos(reader.connections)
            count = reader.message_count
            start = reader.start_time if count else None
            end = reader.end_time - 1 if count else None
            distro = reader.ros_distro
            files = [path / Path(f["path"]).name for f in reader.storage.files] or [
                Path(s.path) for s in reader.storage.storages
            ]
    except Exception as exc:
        problem, files = _metadata_problem(path)
        if problem:
            raise BagError(f"bag '{path}': {problem}") from None
        raise BagError(
            f"bag '{path}' is damaged: cannot read {', '.join(files)} ({_reason(exc)})"
            + _recover_hint(path)
        ) from None
    storage = "mcap" if any(f.name.endswith((".mcap", ".mcap.zstd")) for f in files) else "sqlite3"
    for f in files:  # rosbags reads MCAP without its CRCs: a flipped byte would pass
        if f.suffix == ".mcap":
            s = mcap_salvage.scan(f)
            if s.stop_reason:
                raise BagError(
                    f"bag '{path}' is damaged: {f.name}: {s.stop_reason}" + _recover_hint(path)
                )
    return Bag(path, storage, files, True, topics, count, start, end, distro)


def _metadata_problem(path: Path) -> tuple[str | None, list[str]]:
    """(what is wrong with a bag's metadata.yaml, or None if it looks sound so that a
    failure to open the bag lies in its storage files; the storage file names it lists)."""

    meta = path / "metadata.yaml"
    try:
        doc = YAML(typ="safe").load(meta.read_text())
    except Exception as exc:
        problem, mark = getattr(exc, "problem", None), getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        return f"metadata.yaml is not valid YAML ({problem or _reason(exc)[:120]}{where})", []
    info = doc.get("rosbag2_bagfile_information") if isinstance(doc, dict) else None
    if not isinstance(info, dict):
        return (
            "metadata.yaml has no 'rosbag2_bagfile_information' mapping (not rosbag2 metadata)",
            [],
        )
    for key in (
        "version",
        "storage_identifier",
        "relative_file_paths",
        "topics_with_message_count",
    ):
        if key not in info:
            return f"metadata.yaml lacks '{key}'", []
    files = info["relative_file_paths"]
    if not isinstance(files, list) or not all(isinstance(f, str) for f in files):
        return "metadata.yaml: relative_file_paths is not a list of file names", []
    names = [Path(f).name for f in files]
    missing = [f for f in names if not (path / f).is_file()]
    if missing:
        return f"storage file {', '.join(missing)} listed in metadata.yaml is missing", names
    return None, names


def _settle_sqlite(db: Path) -> None:
    """A writer killed inside a transaction leaves a hot journal; opening the database
    read-write lets SQLite roll the unfinished transaction back (its standard recovery),
    after which rosbags' immutable read-only view is consistent."""
    if Path(f"{db}-journal").exists():
        conn = sqlite3.connect(db)
        try:
            conn.execute("SELECT count(*) FROM sqlite_master").fetchall()
        finally:
            conn.close()


def _open_storage_files(path: Path, files: list[Path], salvage: bool) -> Bag:
    kinds = {STORAGE_SUFFIXES[f.suffix] for f in files}
    if len(kinds) > 1:
        raise BagError(f"bag '{path}' holds both .mcap and .db3 files; name one of them")
    storage = kinds.pop()
    base = path if path.is_dir() else path.parent
    why = (
        "read from its storage files (metadata.yaml ignored)"
        if salvage and (base / "metadata.yaml").is_file()
        else "unfinished recording (no metadata.yaml)"
    )
    if storage == "sqlite3":
        connections, count, start, end = [], 0, None, None
        try:
            for f in files:
                _settle_sqlite(f)
                with Reader(f):
                    pass
        except Exception:  # damaged: take the rows its surviving pages hold
            return _salvage_sqlite(path, files, why)
        try:
            for f in files:
                _settle_sqlite(f)
                with Reader(f) as reader:
                    connections += reader.connections
                    n = reader.message_count
                    if n:
                        count += n
                        start = (
                            reader.start_time if start is None else min(start, reader.start_time)
                        )
                        end = reader.end_time - 1 if end is None else max(end, reader.end_time - 1)
        except Exception as exc:
            raise BagError(f"bag '{path}' cannot be read: {_reason(exc)}") from None
        return Bag(
            path,
            storage,
            files,
            False,
            _topic_infos(connections),
            count,
            start,
            end,
            note=f"{why}: read the committed messages of {', '.join(f.name for f in files)}",
        )
    topics: dict[str, TopicInfo] = {}
    salvaged: dict[Path, dict[int, str]] = {}
    notes, count, start, end = [], 0, None, None
    for f in files:
        try:
            s = mcap_salvage.scan(f)
        except OSError as exc:
            raise BagError(f"bag '{path}': cannot read {f.name}: {_reason(exc)}") from None
        if s.valid_bytes == 0 and s.stop_reason:
            raise BagError(f"bag '{path}': {f.name} is not a readable MCAP file ({s.stop_reason})")
        channels: dict[int, str] = {}
        for cid, ch in s.channels.items():
            schema = s.schemas.get(ch.schema_id)
            if schema is None:
                continue
            msgdef = schema.data.decode("utf-8", "replace")
            offers = _qos_from_channel(ch.metadata.get("offered_qos_profiles", ""))
            digest = ch.metadata.get("topic_type_hash") or digest_of(schema.name, msgdef)
            old = topics.get(ch.topic)
            if old is not None and old.type != schema.name:
                raise BagError(
                    f"topic '{ch.topic}' has two types in the bag ({old.type}, {schema.name})"
                )
            topics[ch.topic] = TopicInfo(
                ch.topic,
                schema.name,
                s.counts.get(cid, 0) + (old.count if old else 0),
                (old.offered_qos if old else ()) + offers,
                digest,
                msgdef,
                schema.encoding,
                ch.message_encoding,
            )
            channels[cid] = ch.topic
        salvaged[f] = channels
        count += s.message_count
        if s.start_ns is not None:
            start = s.start_ns if start is None else min(start, s.start_ns)
            end = s.end_ns if end is None else max(end, s.end_ns)
        notes.append(
            f"{f.name}: {s.message_count} messages in {s.chunks} complete chunks, "
            f"{s.valid_bytes} of {s.file_bytes} bytes"
            + (f" ({s.stop_reason})" if s.stop_reason else " (finished file)")
        )
    return Bag(
        path,
        storage,
        files,
        False,
        topics,
        count,
        start,
        end,
        note=f"{why}: {'; '.join(notes)}",
        _mode="salvage",
        _salvage=salvaged,
    )


def _salvage_sqlite(path: Path, files: list[Path], why: str) -> Bag:
    salvaged, topics, notes = {}, {}, []
    count, start, end = 0, None, None
    for f in files:
        try:
            rows = sqlite_salvage.scan(f)
        except (OSError, sqlite3.DatabaseError) as exc:
            raise BagError(f"bag '{path}': cannot read {f.name}: {_reason(exc)}") from None
        counts = rows.counts()
        for tid, r in rows.topics.items():
            d = rows.definitions.get(r["type"], {})
            old = topics.get(r["name"])
            topics[r["name"]] = TopicInfo(
                r["name"],
                r["type"],
                counts.get(tid, 0) + (old.count if old else 0),
                _qos_from_channel(r.get("offered_qos_profiles") or ""),
                r.get("type_description_hash") or d.get("type_description_hash") or "",
                d.get("encoded_message_definition") or "",
                d.get("encoding") or "",
                r.get("serialization_format") or "cdr",
            )
        if rows.order:
            count += rows.message_count
            start = rows.order[0][0] if start is None else min(start, rows.order[0][0])
            end = rows.order[-1][0] if end is None else max(end, rows.order[-1][0])
        salvaged[f] = rows
        notes.append(f"{f.name}: {rows.message_count} readable messages of a damaged file")
    return Bag(
        path,
        "sqlite3",
        files,
        False,
        topics,
        count,
        start,
        end,
        note=f"{why}: {'; '.join(notes)}",
        _mode="sqlite_salvage",
        _salvage=salvaged,
    )


def _qos_from_channel(text: str) -> tuple[Qos, ...]:
    try:
        return tuple(parse_qos(text)) if text else ()
    except (ReaderError, KeyError, TypeError, ValueError):
        return ()


def _as_bag(bag: Bag | str | Path) -> Bag:
    return bag if isinstance(bag, Bag) else open_bag(bag)


def read_raw(bag: Bag | str | Path, topics: Iterable[str] | None = None) -> Iterator[RawMessage]:
    """(topic, type, timestamp ns, CDR bytes) of ``topics`` (default all), in time order."""
    return _as_bag(bag).raw(topics)


def message_classes(bag: Bag, topics: Iterable[str]) -> dict[str, type]:
    """The installed rclpy class of each topic's type, checked against the bag's type hash.
    BagError for a type that is not installed or was recorded with another definition."""

    classes: dict[str, type] = {}
    for topic in topics:
        info = bag.topics[topic]
        try:
            classes[topic] = import_type(info.type)
        except UnknownTypeError as exc:
            raise BagError(
                f"bag '{bag.path}': topic '{topic}' has message type '{info.type}', "
                f"which is not installed here ({exc})"
            ) from None
        if info.digest:
            try:
                here = registry().hash(info.type)
            except UnknownTypeError:
                here = ""
            if here and here != info.digest:
                raise BagError(
                    f"bag '{bag.path}': topic '{topic}' was recorded with another "
                    f"definition of {info.type} (type hash {info.digest} in the bag, "
                    f"{here} installed)"
                )
    return classes


def read_messages(
    bag: Bag | str | Path, topics: Iterable[str] | None = None
) -> Iterator[BagMessage]:
    """(topic, type, timestamp ns, message) of ``topics`` (default all), in time order, each
    message deserialised into its installed rclpy class."""

    bag = _as_bag(bag)
    selected = bag.select(topics)
    classes = message_classes(bag, selected)
    for raw in bag.raw(selected):
        try:
            msg = deserialize_message(raw.data, classes[raw.topic])
        except Exception as exc:
            raise BagError(
                f"bag '{bag.path}': a message on '{raw.topic}' at {raw.timestamp} ns "
                f"does not deserialise as {raw.type}: {_reason(exc)}"
            ) from None
        yield BagMessage(raw.topic, raw.type, raw.timestamp, msg)
