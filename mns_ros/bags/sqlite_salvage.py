"""Reading the rows a damaged rosbag2 SQLite file still holds.

A cut-off .db3 is refused whole by SQLite ("database disk image is malformed"): its header
names more pages than the file has. A copy cut to whole pages, with the header's page
count set to what is there, opens; every table row whose page survived is then readable.
The messages are walked in rowid order until a missing page stops the walk, then looked up
one id at a time past it (rosbag2 numbers them 1, 2, ...), until many in a row are gone."""

from __future__ import annotations

import shutil
import sqlite3
import struct
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["SqliteSalvage", "scan"]

_GIVE_UP_AFTER = 1000  # missing ids in a row that end the look-ups


@dataclass
class SqliteSalvage:
    path: Path
    topics: dict[int, dict] = field(default_factory=dict)  # id -> the topics table's row
    definitions: dict[str, dict] = field(default_factory=dict)  # type -> its definition row
    order: list[tuple[int, int, int]] = field(default_factory=list)  # (stamp, id, topic id)
    file_bytes: int = 0
    _copy: Path | None = None
    _tmp: tempfile.TemporaryDirectory | None = None

    @property
    def message_count(self) -> int:
        return len(self.order)

    def counts(self) -> dict[int, int]:
        out: dict[int, int] = {}
        for _, _, tid in self.order:
            out[tid] = out.get(tid, 0) + 1
        return out

    def messages(self, topic_ids: set[int]) -> Iterator[tuple[int, int, bytes]]:
        """(topic id, timestamp ns, CDR bytes) of the readable rows, in time order."""
        conn = _connect(self._copy)
        try:
            for t, mid, tid in self.order:
                if tid in topic_ids:
                    row = conn.execute("SELECT data FROM messages WHERE id = ?", (mid,)).fetchone()
                    yield tid, t, bytes(row[0])
        finally:
            conn.close()


def _connect(path: Path) -> sqlite3.Connection:
    return sqlite3.connect(f"file:{path}?mode=ro&immutable=1", uri=True)


def _rows(conn: sqlite3.Connection, table: str) -> list[dict]:
    try:
        cur = conn.execute(f"SELECT * FROM {table}")
        names = [d[0] for d in cur.description]
        return [dict(zip(names, r)) for r in cur.fetchall()]
    except sqlite3.DatabaseError:
        return []


def scan(path: str | Path) -> SqliteSalvage:
    """What of ``path`` is readable; sqlite3.DatabaseError when not even its tables are."""
    state = SqliteSalvage(Path(path), file_bytes=Path(path).stat().st_size)
    state._tmp = tempfile.TemporaryDirectory(prefix="mns_salvage-")
    copy = Path(state._tmp.name) / "bag.db3"
    shutil.copyfile(path, copy)
    with open(copy, "r+b") as f:
        head = f.read(100)
        if len(head) < 100 or not head.startswith(b"SQLite format 3\0"):
            raise sqlite3.DatabaseError("not an SQLite database")
        page = struct.unpack(">H", head[16:18])[0]
        page = 65536 if page == 1 else page
        pages = state.file_bytes // page
        f.truncate(pages * page)
        f.seek(28)
        f.write(struct.pack(">I", pages))
    state._copy = copy
    conn = _connect(copy)
    try:
        conn.execute("SELECT count(*) FROM sqlite_master").fetchone()
        state.topics = {r["id"]: r for r in _rows(conn, "topics") if "id" in r}
        state.definitions = {
            r["topic_type"]: r for r in _rows(conn, "message_definitions") if "topic_type" in r
        }
        seen: set[int] = set()
        last = 0
        try:
            for mid, tid, t in conn.execute("SELECT id, topic_id, timestamp FROM messages"):
                state.order.append((t, mid, tid))
                seen.add(mid)
                last = max(last, mid)
        except sqlite3.DatabaseError:
            missing, mid = 0, last
            while missing < _GIVE_UP_AFTER:
                mid += 1
                try:
                    row = conn.execute(
                        "SELECT topic_id, timestamp FROM messages WHERE id = ?", (mid,)
                    ).fetchone()
                except sqlite3.DatabaseError:
                    row = None
                if row is None or mid in seen:
                    missing += 1
                    continue
                missing = 0
                state.order.append((row[1], mid, row[0]))
    finally:
        conn.close()
    state.order = [o for o in state.order if o[2] in state.topics]
    state.order.sort()
    return state
