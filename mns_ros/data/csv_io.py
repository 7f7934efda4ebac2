"""Plain CSV layout of a grasp dataset, so recordings from other robots can come in.

A dataset directory holds four files:

``motor.csv``   header ``sequence,grasp,instance,success,step,<16 joint names>``; one row
                per control step; values rescaled to [-1, 1] per joint.
``visual.csv``  header ``sequence,grasp,perspective,step,u0,v0,...,u19,v19``; one row per
                step and perspective (0, 90, 180, 270); values rescaled to [-1, 1].
``ranges.csv``  header ``kind,name,lo,hi``; ``joint`` rows (16, radians) and ``retina`` rows
                (40, pixels): the values that map to -1 and 1.
``meta.json``   free metadata (optional on import); ``sequences``: how many the set holds.

``sequence`` is the row index of the instance (0..n-1), ``grasp`` one of power, side,
precision, ``success`` 0 or 1, ``step`` counts from 0 without gaps. Every sequence has a
motor sequence and all four perspectives of the same length. Numbers are written with
enough digits (9 significant for the float32 values, 17 for the ranges) that export then
import gives back the very same arrays.
"""
from __future__ import annotations

import csv
import io
import json
import os

import numpy as np

from ..body import GRASPS, N_JOINTS, N_RETINA, PERSPECTIVES
from ..files import atomic_write_text
from .dataset import GraspDataset

MOTOR, VISUAL, RANGES, META = "motor.csv", "visual.csv", "ranges.csv", "meta.json"
SEQUENCES_KEY = "sequences"  # in meta.json: how many sequences the set holds
RETINA_NAMES = tuple(f"{c}{k}" for k in range(N_RETINA // 2) for c in ("u", "v"))


class CsvFormatError(ValueError):
    """A CSV file that does not follow the layout; the message names file and line."""


def _f32(v: float) -> str:
    return format(float(v), ".9g")


def _csv_text(header: list[str], rows) -> str:
    buf = io.StringIO(newline="")
    w = csv.writer(buf)
    w.writerow(header)
    w.writerows(rows)
    return buf.getvalue()


def export_csv(ds: GraspDataset, directory: str) -> None:
    """Write the four files, each atomically; meta.json also says how many sequences the
    set holds (``sequences``), so that a set cut short is refused on import."""
    os.makedirs(directory, exist_ok=True)
    motor = ([i, GRASPS[ds.grasp[i]], int(ds.instance[i]), int(ds.success[i]), t, *map(_f32, row)]
             for i in range(len(ds)) for t, row in enumerate(ds.motor[i]))
    atomic_write_text(os.path.join(directory, MOTOR), _csv_text(
        ["sequence", "grasp", "instance", "success", "step", *ds.joint_names], motor))
    visual = ([i, GRASPS[ds.grasp[i]], p, t, *map(_f32, row)]
              for i in range(len(ds)) for p_idx, p in enumerate(PERSPECTIVES)
              for t, row in enumerate(ds.visual[i][p_idx]))
    atomic_write_text(os.path.join(directory, VISUAL), _csv_text(
        ["sequence", "grasp", "perspective", "step", *RETINA_NAMES], visual))
    ranges = [*(["joint", n, repr(float(lo)), repr(float(hi))]
                for n, (lo, hi) in zip(ds.joint_names, ds.joint_range)),
              *(["retina", n, repr(float(lo)), repr(float(hi))]
                for n, (lo, hi) in zip(RETINA_NAMES, ds.retina_range))]
    atomic_write_text(os.path.join(directory, RANGES), _csv_text(["kind", "name", "lo", "hi"], ranges))
    meta = {**ds.meta, SEQUENCES_KEY: len(ds)}
    atomic_write_text(os.path.join(directory, META), json.dumps(meta, indent=1, sort_keys=True))


class _Reader:
    def __init__(self, path: str, header: list[str]):
        self.path = path
        if not os.path.exists(path):
            raise CsvFormatError(f"{path}: no such file")
        self._f = open(path, newline="")
        self._rows = csv.reader(self._f)
        got = next(self._rows, None)
        if got is None:
            raise CsvFormatError(f"{path}:1: empty file, expected the header {','.join(header[:5])},...")
        if [h.strip() for h in got[:len(header)]] != header or len(got) != len(header):
            raise CsvFormatError(f"{path}:1: header must be {','.join(header)}; got {','.join(got)}")

    def __iter__(self):
        for row in self._rows:
            yield self._rows.line_num, row

    def error(self, line: int, what: str) -> CsvFormatError:
        return CsvFormatError(f"{self.path}:{line}: {what}")

    def close(self) -> None:
        self._f.close()


def _number(r: _Reader, line: int, field: str, text: str, kind=float):
    try:
        v = kind(text)
    except ValueError:
        raise r.error(line, f"{field} '{text}' is not {'an integer' if kind is int else 'a number'}") from None
    if kind is float and not np.isfinite(v):
        raise r.error(line, f"{field} is {text}, expected a finite number")
    return v


def _values(r: _Reader, line: int, row: list[str], start: int, names, lo=-1.0, hi=1.0) -> list[float]:
    vals = [_number(r, line, names[k], row[start + k]) for k in range(len(names))]
    for k, v in enumerate(vals):
        if not lo - 1e-6 <= v <= hi + 1e-6:
            raise r.error(line, f"{names[k]} = {v} is outside [{lo:g}, {hi:g}]")
    return vals


def _grasp(r: _Reader, line: int, text: str) -> int:
    if text not in GRASPS:
        raise r.error(line, f"unknown grasp '{text}'; expected one of {', '.join(GRASPS)}")
    return GRASPS.index(text)


def _check_step(r: _Reader, line: int, step: int, expected: int) -> None:
    if step != expected:
        raise r.error(line, f"step {step} where step {expected} was expected (steps count from 0 without gaps)")


def import_csv(directory: str) -> GraspDataset:
    """Read a dataset directory; raises CsvFormatError naming the file and line of the
    first problem."""
    ranges_path = os.path.join(directory, RANGES)
    r = _Reader(ranges_path, ["kind", "name", "lo", "hi"])
    joints: list[tuple[str, float, float]] = []
    retina: list[tuple[float, float]] = []
    try:
        for line, row in r:
            if len(row) != 4:
                raise r.error(line, f"expected 4 fields (kind,name,lo,hi), got {len(row)}")
            lo, hi = _number(r, line, "lo", row[2]), _number(r, line, "hi", row[3])
            if not hi > lo:
                raise r.error(line, f"hi ({hi}) must be greater than lo ({lo})")
            if row[0] == "joint":
                joints.append((row[1], lo, hi))
            elif row[0] == "retina":
                retina.append((lo, hi))
            else:
                raise r.error(line, f"kind '{row[0]}' must be joint or retina")
    finally:
        r.close()
    if len(joints) != N_JOINTS or len(retina) != N_RETINA:
        raise CsvFormatError(f"{ranges_path}: needs {N_JOINTS} joint and {N_RETINA} retina rows, "
                             f"got {len(joints)} and {len(retina)}")
    joint_names = [j[0] for j in joints]

    motor_path = os.path.join(directory, MOTOR)
    r = _Reader(motor_path, ["sequence", "grasp", "instance", "success", "step", *joint_names])
    seqs: dict[int, dict] = {}
    try:
        for line, row in r:
            if len(row) != 5 + N_JOINTS:
                raise r.error(line, f"expected {5 + N_JOINTS} fields, got {len(row)}")
            i = _number(r, line, "sequence", row[0], int)
            if i < 0:
                raise r.error(line, f"sequence {i} must be >= 0")
            g = _grasp(r, line, row[1])
            inst = _number(r, line, "instance", row[2], int)
            if row[3] not in ("0", "1"):
                raise r.error(line, f"success '{row[3]}' must be 0 or 1")
            step = _number(r, line, "step", row[4], int)
            s = seqs.setdefault(i, dict(grasp=g, instance=inst, success=row[3] == "1", motor=[], line=line))
            if (s["grasp"], s["instance"], s["success"]) != (g, inst, row[3] == "1"):
                raise r.error(line, f"sequence {i} changes its grasp, instance or success label "
                                    f"(first given on line {s['line']})")
            _check_step(r, line, step, len(s["motor"]))
            s["motor"].append(_values(r, line, row, 5, joint_names))
    finally:
        r.close()
    if sorted(seqs) != list(range(len(seqs))):
        raise CsvFormatError(f"{motor_path}: sequence ids must be 0..n-1 without gaps")

    visual_path = os.path.join(directory, VISUAL)
    r = _Reader(visual_path, ["sequence", "grasp", "perspective", "step", *RETINA_NAMES])
    vis: dict[tuple[int, int], list] = {}
    try:
        for line, row in r:
            if len(row) != 4 + N_RETINA:
                raise r.error(line, f"expected {4 + N_RETINA} fields, got {len(row)}")
            i = _number(r, line, "sequence", row[0], int)
            if i not in seqs:
                raise r.error(line, f"sequence {i} has no motor rows in {MOTOR}")
            if _grasp(r, line, row[1]) != seqs[i]["grasp"]:
                raise r.error(line, f"sequence {i} is a {GRASPS[seqs[i]['grasp']]} grasp in {MOTOR}")
            p = _number(r, line, "perspective", row[2], int)
            if p not in PERSPECTIVES:
                raise r.error(line, f"perspective {p} must be one of {', '.join(map(str, PERSPECTIVES))}")
            rows = vis.setdefault((i, p), [])
            _check_step(r, line, _number(r, line, "step", row[3], int), len(rows))
            rows.append(_values(r, line, row, 4, RETINA_NAMES))
    finally:
        r.close()
    motor, visual = [], []
    for i in range(len(seqs)):
        T = len(seqs[i]["motor"])
        per = []
        for p in PERSPECTIVES:
            rows = vis.get((i, p), [])
            if len(rows) != T:
                raise CsvFormatError(f"{visual_path}: sequence {i} perspective {p} has {len(rows)} "
                                     f"steps, its motor sequence {T}")
            per.append(rows)
        motor.append(np.array(seqs[i]["motor"], dtype=np.float32))
        visual.append(np.array(per, dtype=np.float32))
    meta_path = os.path.join(directory, META)
    meta = {}
    if os.path.exists(meta_path):
        try:
            with open(meta_path) as f:
                meta = json.load(f)
        except json.JSONDecodeError as exc:
            raise CsvFormatError(f"{meta_path}:{exc.lineno}: not valid JSON ({exc.msg})") from None
        if not isinstance(meta, dict):
            raise CsvFormatError(f"{meta_path}:1: must hold a JSON object")
        said = meta.pop(SEQUENCES_KEY, None)
        if said is None and isinstance(meta.get("placements"), list):  # one per instance
            said = len(meta["placements"])
        if said is not None and said != len(seqs):
            raise CsvFormatError(
                f"{motor_path}: {len(seqs)} sequences, but {META} says the set holds {said} "
                f"(cut short?)")
    return GraspDataset(
        grasp=[seqs[i]["grasp"] for i in range(len(seqs))],
        instance=[seqs[i]["instance"] for i in range(len(seqs))],
        success=[seqs[i]["success"] for i in range(len(seqs))],
        motor=motor, visual=visual, joint_names=tuple(joint_names),
        joint_range=np.array([j[1:] for j in joints]), retina_range=np.array(retina), meta=meta)
