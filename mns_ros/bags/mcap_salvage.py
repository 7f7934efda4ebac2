"""Reading what a killed or cut-off recording left in an MCAP file.

rosbags reads MCAP only through its summary and footer, which a writer puts at the end when
it closes. Without them, the ``mcap`` library's StreamReader can still walk the records
from the start. Here every record must be complete (a short read ends the walk, where the
StreamReader alone would hand on a shortened record) and every chunk must decompress and
parse in full; the walk stops at the first record that does not, and reports where and why.
Schemas and channels are taken from inside chunks as well as from the top level, so a
chunk's messages are decoded with the definitions written before it."""

from __future__ import annotations

import struct
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import BinaryIO

from mcap.exceptions import EndOfFile, McapError
from mcap.records import Channel, Chunk, Footer, Message, Schema
from mcap.stream_reader import StreamReader, breakup_chunk

_DAMAGE = (
    McapError,
    struct.error,
    ValueError,
    UnicodeDecodeError,
    OverflowError,
    MemoryError,
    EOFError,
)


class _Exact:
    """A file whose reads return exactly what was asked for, or raise EndOfFile."""

    def __init__(self, f: BinaryIO):
        self._f = f

    def read(self, n: int = -1) -> bytes:
        data = self._f.read(n)
        if n >= 0 and len(data) != n:
            raise EndOfFile()
        return data

    def tell(self) -> int:
        return self._f.tell()


@dataclass
class Salvage:
    """What a walk over one MCAP file found. ``stop_reason`` is None when the file ended in
    a proper footer (it was finished)."""

    path: Path
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    counts: dict[int, int] = field(default_factory=dict)
    start_ns: int | None = None
    end_ns: int | None = None
    chunks: int = 0
    valid_bytes: int = 0
    file_bytes: int = 0
    stop_reason: str | None = None

    @property
    def message_count(self) -> int:
        return sum(self.counts.values())

    @property
    def finished(self) -> bool:
        return self.stop_reason is None


def _walk(path: Path, state: Salvage) -> Iterator[list]:
    """Yield the records of each complete top-level record (a chunk's content as one list);
    fills ``state`` with where the walk ended and why."""
    state.file_bytes = path.stat().st_size
    with path.open("rb") as f:
        exact = _Exact(f)
        reader = StreamReader(
            exact, emit_chunks=True, validate_crcs=True, record_size_limit=max(state.file_bytes, 1)
        )
        records = reader.records
        last = None
        while True:
            try:
                record = next(records)
            except StopIteration:
                state.stop_reason = None if isinstance(last, Footer) else "no footer"
                return
            except EndOfFile:
                state.stop_reason = (
                    f"the file ends inside a record after byte {state.valid_bytes}"
                    if f.tell() > state.valid_bytes
                    else f"the file ends after byte {state.valid_bytes} without a footer"
                )
                return
            except _DAMAGE as exc:
                state.stop_reason = f"damaged record after byte {state.valid_bytes}: {exc}"
                return
            last = record
            if isinstance(record, Chunk):
                try:
                    content = breakup_chunk(record, validate_crc=True)
                except _DAMAGE as exc:
                    state.stop_reason = f"damaged chunk after byte {state.valid_bytes}: {exc}"
                    return
                state.chunks += 1
            else:
                content = [record]
            state.valid_bytes = f.tell()
            yield content
            if isinstance(record, Footer):
                state.stop_reason = None
                state.valid_bytes = state.file_bytes  # the closing magic follows the footer
                return


def scan(path: str | Path) -> Salvage:
    """Walk the file once: definitions, per-channel counts, time range, where it ends."""
    state = Salvage(Path(path))
    for content in _walk(state.path, state):
        for rec in content:
            if isinstance(rec, Schema):
                state.schemas[rec.id] = rec
            elif isinstance(rec, Channel):
                state.channels[rec.id] = rec
            elif isinstance(rec, Message):
                state.counts[rec.channel_id] = state.counts.get(rec.channel_id, 0) + 1
                t = rec.log_time
                state.start_ns = t if state.start_ns is None else min(state.start_ns, t)
                state.end_ns = t if state.end_ns is None else max(state.end_ns, t)
    if (
        state.schemas == {}
        and state.channels == {}
        and state.valid_bytes == 0
        and state.stop_reason
    ):
        state.stop_reason = f"not an MCAP file ({state.stop_reason})"
    return state


def messages(path: str | Path, channel_ids: set[int] | None = None) -> Iterator[Message]:
    """The salvageable messages in log-time order within each chunk (a recorder's chunks
    follow one another in time)."""
    state = Salvage(Path(path))
    for content in _walk(state.path, state):
        msgs = [
            r
            for r in content
            if isinstance(r, Message) and (channel_ids is None or r.channel_id in channel_ids)
        ]
        msgs.sort(key=lambda m: m.log_time)
        yield from msgs
