"""A run directory: everything ``mns train`` produced, and what the live nodes load.

    RUN_DIR/
      run.json        manifest: format version, mns_ros version, status, profile, seed, the
                      exact command, dataset source and checksums, every parameter, the
                      train/test split, which BAL net is live, durations
      encoding.json   joint_names, joint_range (rad), retina_range (px): the rescaling to
                      [-1, 1] the nodes must apply exactly as the dataset did
      dataset.npz     the GraspDataset trained on (GraspDataset.load); rows of the split
      f5_msom.npz     F5 MSOM (MSOM.load; meta: area, k)
      stsp_msom.npz   STSp MSOM (MSOM.load; meta: area, k)
      pf_bal.npz      the live PF BAL net, one net (BAL.load; meta: which of the trained
                      nets, by which criterion)
      stsa_som.npz    STSa SOM with lateral weights (STSa.load; meta: k, motor input)
      readout.npz     recognition read-out (inference.Readout.load)
      curves.npz      learning curves and report data (per-epoch BAL measures over nets...)
      metrics.json    every measure (mns evaluate prints the same)
      report/         PNG figures and summary.md (mns report)

One file per model (mns_ros.models.io). ``RunDir(path).validate()`` raises
:class:`RunDirError` naming the first missing or damaged file.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from ..data.dataset import GraspDataset
from ..models.bal import BAL
from ..models.io import ModelFileError, load_npz
from ..models.msom import MSOM
from ..models.som import STSa
from .inference import AreaCoder, Encoding, Mind, Readout

FORMAT_VERSION = 1
CURVES_KIND = "mns_curves"
CURVES_VERSION = 1

FILES = {
    "run.json": "the run manifest",
    "encoding.json": "the input encoding",
    "dataset.npz": "the grasp dataset",
    "f5_msom.npz": "the F5 MSOM",
    "stsp_msom.npz": "the STSp MSOM",
    "pf_bal.npz": "the PF BAL net",
    "stsa_som.npz": "the STSa map",
    "readout.npz": "the recognition read-out",
    "curves.npz": "the learning curves",
    "metrics.json": "the metrics",
}


class RunDirError(ValueError):
    """A run directory that is missing, incomplete or damaged; the message names the file."""


class RunDir:
    """Read access to a run directory (see the module docstring). Loaders raise
    RunDirError naming the file when it is missing or damaged."""

    def __init__(self, path: str | os.PathLike):
        self.path = Path(path)

    def __repr__(self) -> str:
        return f"RunDir({str(self.path)!r})"

    def file(self, name: str) -> Path:
        return self.path / name

    @property
    def report_dir(self) -> Path:
        return self.path / "report"

    # ------------------------------------------------------------------ checks
    def _need(self, name: str) -> Path:
        if not self.path.is_dir():
            raise RunDirError(f"{self.path}: not a run directory (no such directory)")
        p = self.file(name)
        if not p.is_file():
            raise RunDirError(
                f"{self.path}: missing {name} ({FILES.get(name, name)}); "
                f"the run is incomplete - train it again"
            )
        return p

    def _json(self, name: str) -> dict:
        p = self._need(name)
        try:
            data = json.loads(p.read_text())
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise RunDirError(
                f"{p}: damaged {FILES.get(name, name)} ({type(exc).__name__}: {exc})"
            ) from None
        if not isinstance(data, dict):
            raise RunDirError(f"{p}: damaged {FILES.get(name, name)} (not a JSON object)")
        return data

    def _model(self, name: str, loader):
        p = self._need(name)
        try:
            return loader(p)
        except ModelFileError as exc:
            raise RunDirError(f"{self.path}: damaged {name} ({FILES[name]}): {exc}") from None

    def validate(self) -> RunDir:
        """Check that every file is present, readable and consistent with the others;
        RunDirError naming the first problem. Returns self."""
        m = self.manifest()
        if m.get("format_version") != FORMAT_VERSION:
            raise RunDirError(
                f"{self.file('run.json')}: run format version {m.get('format_version')!r}, "
                f"this mns_ros reads version {FORMAT_VERSION}"
            )
        if m.get("status") != "complete":
            raise RunDirError(
                f"{self.path}: the run did not complete (status {m.get('status')!r}); "
                f"train it again"
            )
        for name in FILES:
            self._need(name)
        self.check_files(m)
        enc = self.encoding()
        ds = self.dataset()
        if (
            ds.joint_names != enc.joint_names
            or not np.allclose(ds.joint_range, enc.joint_range)
            or not np.allclose(ds.retina_range, enc.retina_range)
        ):
            raise RunDirError(f"{self.file('encoding.json')}: does not match dataset.npz")
        train, test = self.split()
        rows = np.concatenate([train, test])
        if rows.size and (
            rows.min() < 0 or rows.max() >= len(ds) or np.unique(rows).size != rows.size
        ):
            raise RunDirError(
                f"{self.file('run.json')}: the split does not index dataset.npz "
                f"({len(ds)} instances) once each"
            )
        self.mind()
        self.curves()
        self.metrics()
        return self

    def check_files(self, manifest: dict | None = None) -> None:
        """Every file listed in run.json still has the sha256 it had when the run was
        written; RunDirError naming the first that does not (changed or damaged)."""

        m = manifest if manifest is not None else self.manifest()
        for name, digest in (m.get("files") or {}).items():
            p = self._need(name)
            h = hashlib.sha256(p.read_bytes()).hexdigest()
            if h != digest:
                raise RunDirError(
                    f"{self.path}: {name} ({FILES.get(name, name)}) was changed or damaged since "
                    f"training (sha256 differs from run.json)"
                )

    # ------------------------------------------------------------------ loaders
    def manifest(self) -> dict[str, Any]:
        return self._json("run.json")

    def metrics(self) -> dict[str, Any]:
        return self._json("metrics.json")

    def encoding(self) -> Encoding:
        d = self._json("encoding.json")
        try:
            return Encoding.from_json(d)
        except (KeyError, TypeError, ValueError) as exc:
            raise RunDirError(
                f"{self.file('encoding.json')}: damaged input encoding ({exc})"
            ) from None

    def dataset(self) -> GraspDataset:
        return self._model("dataset.npz", GraspDataset.load)

    def split(self) -> tuple[np.ndarray, np.ndarray]:
        """(train rows, test rows) into ``dataset()``."""
        s = self.manifest().get("split")
        try:
            return (
                np.asarray(s["train"], dtype=np.int64).reshape(-1),
                np.asarray(s["test"], dtype=np.int64).reshape(-1),
            )
        except (KeyError, TypeError, ValueError):
            raise RunDirError(f"{self.file('run.json')}: damaged (no train/test split)") from None

    def heldout(self) -> GraspDataset:
        """The held-out instances (never seen in training): what the demo replays."""
        return self.dataset().subset(self.split()[1])

    def f5(self) -> MSOM:
        return self._model("f5_msom.npz", MSOM.load)

    def stsp(self) -> MSOM:
        return self._model("stsp_msom.npz", MSOM.load)

    def k(self, area: str) -> int:
        """k of the k-WTA of an area: "F5", "STSp" or "STSa"."""
        name = {"F5": "f5_msom.npz", "STSp": "stsp_msom.npz", "STSa": "stsa_som.npz"}.get(area)
        if name is None:
            raise ValueError(f"area: expected F5, STSp or STSa, got {area!r}")
        model = {"F5": self.f5, "STSp": self.stsp, "STSa": self.stsa}[area]()
        return self._k_of(model, name)

    def _k_of(self, model, name: str) -> int:
        try:
            k = int(model.meta["k"])
        except (KeyError, TypeError, ValueError):
            raise RunDirError(f"{self.file(name)}: damaged (no k in its metadata)") from None
        if not 1 <= k <= model.n_units:
            raise RunDirError(f"{self.file(name)}: k = {k} outside 1..{model.n_units}")
        return k

    def pf(self) -> BAL:
        """The live PF BAL net (one net)."""
        return self._model("pf_bal.npz", BAL.load)

    def stsa(self) -> STSa:
        return self._model("stsa_som.npz", STSa.load)

    def readout(self) -> Readout:
        return self._model("readout.npz", Readout.load)

    def curves(self) -> dict[str, np.ndarray]:
        arrays, meta, _ = self._model(
            "curves.npz", lambda p: load_npz(p, CURVES_KIND, CURVES_VERSION)
        )
        arrays["__meta__"] = meta
        return arrays

    def coders(self) -> tuple[AreaCoder, AreaCoder]:
        f5, stsp = self.f5(), self.stsp()
        return (self._coder(f5, "f5_msom.npz", "F5"), self._coder(stsp, "stsp_msom.npz", "STSp"))

    def _coder(self, msom: MSOM, name: str, area: str) -> AreaCoder:
        response = msom.meta.get("response", "last")  # runs before the option: the thesis's
        try:
            return AreaCoder(msom, self._k_of(msom, name), area, response)
        except ValueError as exc:
            raise RunDirError(f"{self.file(name)}: damaged ({exc})") from None

    def mind(self) -> Mind:
        """Every trained part, assembled (inference.Mind); RunDirError if they do not fit."""
        f5, stsp = self.coders()
        stsa = self.stsa()
        try:
            return Mind(
                f5,
                stsp,
                self.pf(),
                stsa,
                self._k_of(stsa, "stsa_som.npz"),
                self.readout(),
                self.encoding(),
                stsa.meta.get("motor", "mirror"),
                float(stsa.meta.get("motor_weight", 1.0)),
            )
        except ValueError as exc:
            if isinstance(exc, RunDirError):
                raise
            raise RunDirError(f"{self.path}: the models do not fit together ({exc})") from None
