"""Bags and files in the field (issue 14, item 11): a cut-off SQLite bag is salvaged as far
as its pages survive (and the hint to recover is given only when recovering works); an
MCAP file with nothing complete is not "recovered" into an empty bag; flipped bytes in an
MCAP chunk fail its CRC; a CSV set cut short is refused; files whose loss would lose work
are replaced atomically; `mns train --force` keeps the old run until the new one is done."""

from __future__ import annotations

import ast
import json
import shutil
from pathlib import Path

import bag_publisher as episodes
import numpy as np
import pytest
from helpers import serialize

from mns_ros.bags.reader import open_bag, read_raw
from mns_ros.bags.writer import BagWriter
from mns_ros.data.csv_io import CsvFormatError, export_csv, import_csv
from mns_ros.data.synthetic import synthetic_dataset
from mns_ros.ros.introspect import type_string

pytestmark = pytest.mark.unit

ROOT = Path(__file__).resolve().parents[1]


def bag(path: Path, storage: str = "mcap", flush_at: int | None = None) -> Path:
    """The test publisher's episode of 3 grasps of 20 steps; ``flush_at``: end the first
    MCAP chunk after that many messages."""
    w = BagWriter(path, storage=storage).open()
    items = episodes.episode_messages(3, 20)
    for i, (topic, msg) in enumerate(items):
        if topic not in w.connections:
            w.add_topic(topic, type_string(type(msg)))
        w.write(topic, 10_000_000_000 + i * 1_000_000, serialize(msg))
        if flush_at is not None and i + 1 == flush_at:
            w.flush()
    w.close()
    return path


def one_line(out, code: int = 2) -> str:
    assert out.returncode == code, (out.returncode, out.stdout, out.stderr)
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in out.stderr, out.stderr
    return lines[0]


def test_a_cut_off_sqlite_bag_is_salvaged_as_its_hint_says(tmp_path, mns):
    good = bag(tmp_path / "good", "sqlite3")
    db = good / "good.db3"
    cut = tmp_path / "cut"
    shutil.copytree(good, cut)
    (cut / db.name).write_bytes(db.read_bytes()[: db.stat().st_size // 2])
    err = one_line(mns("bag", "info", str(cut)))
    assert "is damaged" in err and f"'mns bag recover {cut}' salvages its" in err, err
    n = int(err.split("salvages its ")[1].split()[0])
    out = mns("bag", "recover", str(cut), "-o", str(tmp_path / "fixed"))
    assert out.returncode == 0, out.stderr
    fixed = open_bag(tmp_path / "fixed")
    assert fixed.finished and fixed.message_count == n > 0
    # what was salvaged is what was written, no message changed or invented
    original = {(m.topic, m.timestamp): m.data for m in read_raw(good)}
    for m in read_raw(fixed):
        assert original[(m.topic, m.timestamp)] == m.data


def test_an_mcap_with_nothing_complete_is_not_recovered(tmp_path, mns):
    good = bag(tmp_path / "good")
    short = tmp_path / "short"
    shutil.copytree(good, short)
    (short / "good.mcap").write_bytes((good / "good.mcap").read_bytes()[:100])
    err = one_line(mns("bag", "recover", str(short)))
    assert "nothing to recover" in err
    assert not (tmp_path / "short_recovered").exists()
    err = one_line(mns("bag", "info", str(short)))
    assert "is damaged" in err and "nothing in it can be salvaged" in err, err


def test_flipped_bytes_in_a_chunk_fail_its_crc(tmp_path, mns):
    good = bag(tmp_path / "good", flush_at=40)  # chunk 1: 40 messages, chunk 2: the rest
    data = bytearray((good / "good.mcap").read_bytes())
    at = int(len(data) * 0.6)  # inside the second chunk
    data[at : at + 41] = bytes(b ^ 0xFF for b in data[at : at + 41])
    flipped = tmp_path / "flipped"
    shutil.copytree(good, flipped)
    (flipped / "good.mcap").write_bytes(bytes(data))
    for verb in (("bag", "info"), ("play",)):
        err = one_line(mns(*verb, str(flipped)))
        assert "crc validation failed" in err and "salvages its 40 readable messages" in err, err
    out = mns("bag", "recover", str(flipped), "-o", str(tmp_path / "fixed"))
    assert out.returncode == 0, out.stderr
    assert open_bag(tmp_path / "fixed").message_count == 40
    assert open_bag(good).message_count > 40  # the good file passes its CRCs


def _cut_csv(directory: Path, keep: int) -> None:
    """Keep the rows of the first ``keep`` sequences only: a copy cut at a boundary."""
    for name in ("motor.csv", "visual.csv"):
        lines = (directory / name).read_text().splitlines(keepends=True)
        (directory / name).write_text(
            "".join([lines[0]] + [ln for ln in lines[1:] if int(ln.split(",")[0]) < keep])
        )


def test_a_csv_set_cut_at_a_sequence_boundary_is_refused(tmp_path):
    ds = synthetic_dataset(2, seed=0)
    export_csv(ds, str(tmp_path / "csv"))
    assert json.loads((tmp_path / "csv" / "meta.json").read_text())["sequences"] == len(ds)
    assert len(import_csv(str(tmp_path / "csv"))) == len(ds)
    _cut_csv(tmp_path / "csv", 3)
    with pytest.raises(
        CsvFormatError, match=f"3 sequences, but meta.json says the set holds {len(ds)}"
    ):
        import_csv(str(tmp_path / "csv"))


def test_a_failed_csv_export_leaves_the_previous_files_whole(tmp_path):
    ds = synthetic_dataset(2, seed=0)
    export_csv(ds, str(tmp_path))
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    bad = synthetic_dataset(2, seed=1)
    bad.visual[-1] = np.full(bad.visual[-1].shape, "x", dtype=object)  # fails late
    with pytest.raises(ValueError):
        export_csv(bad, str(tmp_path))
    assert (tmp_path / "visual.csv").read_bytes() == before["visual.csv"]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(before)  # no temporary left


@pytest.mark.parametrize(
    "module, writer",
    [
        ("mns_ros/motor/train.py", "atomic_write_json"),
        ("mns_ros/pipeline/report.py", "atomic_write_text"),
        ("mns_ros/data/csv_io.py", "atomic_write_text"),
    ],
)
def test_work_files_are_written_atomically(module, writer):
    """training.json, the report's summary.md and the CSV export: no open(..., 'w') or
    write_text that a crash would leave half-written; the atomic helper instead."""
    tree = ast.parse((ROOT / module).read_text())
    calls = [n for n in ast.walk(tree) if isinstance(n, ast.Call)]
    names = {getattr(c.func, "id", getattr(c.func, "attr", "")) for c in calls}
    assert writer in names
    assert "write_text" not in names and "write_bytes" not in names
    for c in calls:
        if getattr(c.func, "id", "") == "open":
            modes = [a.value for a in c.args[1:2] if isinstance(a, ast.Constant)]
            assert not any("w" in m for m in modes), (module, c.lineno)


TINY = [
    "f5.epochs=10",
    "stsp.epochs=10",
    "bal.nets=1",
    "bal.phase1_epochs=100",
    "bal.phase2_epochs=100",
    "bal.measure_every=50",
    "stsa.epochs=4",
    "f5.rows=8",
    "f5.cols=8",
    "f5.k=8",
    "stsp.rows=8",
    "stsp.cols=8",
    "stsp.k=8",
]


@pytest.mark.slow
def test_train_force_keeps_the_old_run_until_the_new_one_is_complete(tmp_path, mns):
    good, few = tmp_path / "good.npz", tmp_path / "few.npz"
    synthetic_dataset(4, seed=0, spread=2.0).save(str(good))
    synthetic_dataset(1, seed=0).save(str(few))
    out = tmp_path / "run"
    tiny = [a for item in TINY for a in ("--set", item)]
    args = ["--out", str(out), "--quiet", "--no-report", *tiny]
    first = mns("train", "--dataset", str(good), *args, "--seed", "1", timeout=300)
    assert first.returncode == 0, first.stderr
    (out / "notes.txt").write_text("mine")
    files = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    # a training that fails leaves the old run as it was
    err = one_line(mns("train", "--dataset", str(few), *args, "--force", timeout=300))
    assert "instance(s) of the power grasp" in err
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()} == files
    # one that succeeds replaces it whole, keeps what else was in it, leaves nothing beside
    again = mns("train", "--dataset", str(good), *args, "--force", "--seed", "2", timeout=300)
    assert again.returncode == 0, again.stderr
    man = json.loads((out / "run.json").read_text())
    assert man["seed"] == 2 and man["status"] == "complete"
    assert (out / "notes.txt").read_text() == "mine"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["few.npz", "good.npz", "run"]
