"""Writing rosbag2 directories with the ``rosbags`` library: metadata.yaml version 8 (what
Humble and Jazzy parse; version 9 changed the QoS field's form) and one storage file, MCAP
by default or sqlite3.

What a killed writer leaves (the crash guarantee, docs/BAGS.md): rosbags writes MCAP in
chunks of at most 1 MiB and SQLite in one transaction, both only complete at close. The
storage classes here add :meth:`BagWriter.flush`, which ends the pending MCAP chunk (with its
message index) and hands it to the OS, or commits the SQLite transaction. A recorder that
flushes every ``F`` seconds therefore loses at most the messages of the last ``F`` seconds
when it is killed; everything flushed stays readable (:mod:`mns_ros.bags.reader` recovers
bags without a metadata.yaml and :func:`mns_ros.bags.recover.recover_bag` finishes them)."""

from __future__ import annotations

import struct
import zlib
from collections.abc import Sequence
from pathlib import Path

from rosbags.interfaces import Connection, Qos
from rosbags.rosbag2 import Writer, WriterError
from rosbags.rosbag2.enums import CompressionFormat, CompressionMode, StoragePlugin
from rosbags.rosbag2.storage_mcap import McapWriter
from rosbags.rosbag2.storage_sqlite3 import Sqlite3Writer

from .. import __version__
from .types import TypeRegistry, registry

METADATA_VERSION = 8
STORAGES = ("mcap", "sqlite3")
COMPRESSIONS = ("none", "zstd")


# In a Chunk record: opcode (1), record length (8), start and end time, uncompressed size
# (8 each), then the CRC-32 of the uncompressed records (4).
_CHUNK_CRC_AT = 1 + 8 + 3 * 8


class _FlushingMcapWriter(McapWriter):
    """rosbags' MCAP storage, with chunks that can be ended on demand and that carry their
    CRC (rosbags writes 0, which readers take as "not checked", so flipped bytes in a
    chunk went unnoticed). Each chunk carries the schema and channel records of topics
    added since the previous one, so every chunk on disk can be decoded by itself."""

    def close_chunk(self) -> None:
        crc = zlib.crc32(self.chunk.bio.getbuffer())
        start = self.bio.tell()
        super().close_chunk()
        end = self.bio.tell()
        self.bio.seek(start + _CHUNK_CRC_AT)
        self.bio.write(struct.pack("<I", crc))
        self.bio.seek(end)
        self.bio.flush()

    def flush(self) -> None:
        if self.chunk.msgs:  # an empty chunk would carry an inverted time range
            self.close_chunk()


class _FlushingSqlite3Writer(Sqlite3Writer):
    """rosbags' SQLite storage, committing on demand (rosbags commits only at close)."""

    def flush(self) -> None:
        self.conn.commit()


class _Writer(Writer):
    STORAGE_PLUGINS = {
        StoragePlugin.SQLITE3: _FlushingSqlite3Writer,
        StoragePlugin.MCAP: _FlushingMcapWriter,
    }


class BagWriter:
    """A rosbag2 directory being written. Use as a context manager, or call :meth:`open`
    and :meth:`close`; :meth:`abort` leaves the storage file without metadata."""

    def __init__(
        self,
        path: str | Path,
        storage: str = "mcap",
        compression: str = "none",
        types: TypeRegistry | None = None,
    ):
        if storage not in STORAGES:
            raise ValueError(f"storage must be one of {', '.join(STORAGES)}, got '{storage}'")
        if compression not in COMPRESSIONS:
            raise ValueError(
                f"compression must be one of {', '.join(COMPRESSIONS)}, got '{compression}'"
            )
        if compression != "none" and storage != "mcap":
            raise ValueError("compression is available for mcap storage only (zstd chunks)")
        self.path = Path(path)
        if self.path.exists():
            raise ValueError(f"'{self.path}' exists already; a bag is never written over")
        self.storage = storage
        self.types = types or registry()
        self._writer = _Writer(
            self.path, version=METADATA_VERSION, storage_plugin=StoragePlugin[storage.upper()]
        )
        if compression == "zstd":
            self._writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        # A non-empty custom_data: rosbags writes 'custom_data: null' for an empty one, which
        # is not a map for the yaml-cpp readers of ros2 bag.

        self._writer.set_custom_data("mns_ros.version", __version__)
        self.connections: dict[str, Connection] = {}
        self.counts: dict[str, int] = {}
        self.is_open = False

    @property
    def storage_file(self) -> Path:
        return self.path / f"{self.path.name}.{'mcap' if self.storage == 'mcap' else 'db3'}"

    def open(self) -> BagWriter:
        try:
            self._writer.open()
        except (WriterError, OSError) as exc:
            raise ValueError(f"cannot create bag '{self.path}': {exc}") from None
        self.is_open = True
        return self

    def set_custom_data(self, key: str, value: str) -> None:
        """A key/value pair for metadata.yaml's custom_data."""
        self._writer.set_custom_data(key, str(value))

    def add_topic(
        self,
        topic: str,
        type_name: str,
        offered_qos: Sequence[Qos] = (),
        msgdef: str | None = None,
        digest: str | None = None,
    ) -> Connection:
        """Register a topic. The definition comes from the type registry unless given (as
        read from another bag). Raises UnknownTypeError for a type without a definition."""
        if topic in self.connections:
            raise ValueError(f"topic '{topic}' is in the bag already")
        if msgdef is None or not digest:
            type_name = self.types.ensure(type_name)
            msgdef, digest = self.types.definition(type_name)
        conn = self._writer.add_connection(
            topic, type_name, msgdef=msgdef, rihs01=digest, offered_qos_profiles=list(offered_qos)
        )
        self.connections[topic] = conn
        self.counts[topic] = 0
        return conn

    def write(self, topic: str, timestamp_ns: int, data: bytes) -> None:
        """Append one serialised (CDR) message received at ``timestamp_ns``."""
        self._writer.write(self.connections[topic], int(timestamp_ns), data)
        self.counts[topic] += 1

    def flush(self) -> None:
        """Make everything written so far survive the death of this process."""
        self._writer.storage.flush()

    @property
    def message_count(self) -> int:
        return sum(self.counts.values())

    def close(self) -> None:
        """Finish the storage file (MCAP summary and footer) and write metadata.yaml."""
        if self.is_open:
            self.is_open = False
            self._writer.close()

    def abort(self) -> None:
        if self.is_open:
            self.is_open = False
            self._writer.abort()

    def __enter__(self) -> BagWriter:
        return self.open()

    def __exit__(self, exc_type, exc, tb) -> None:
        # Even after an error elsewhere, finish the bag: what was recorded is worth keeping.
        try:
            self.close()
        except BaseException:
            self.abort()
            if exc_type is None:
                raise
