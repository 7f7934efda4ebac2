"""The trained run a node loads (its ``run_dir`` parameter): a missing or damaged run or
model file stops the node with that file's message."""

from __future__ import annotations

from contextlib import contextmanager

from ..models.io import ModelFileError
from ..paths import resolve_run_dir
from ..pipeline.rundir import RunDir, RunDirError
from .errors import StartupError

__all__ = ["load_run", "loading"]


@contextmanager
def loading():
    """Model loading at start-up: RunDirError or ModelFileError becomes a StartupError."""
    try:
        yield
    except (RunDirError, ModelFileError) as exc:
        raise StartupError(str(exc)) from None


def load_run(value: str) -> RunDir:
    """The RunDir of a ``run_dir`` parameter value (empty: the shipped run)."""
    return RunDir(resolve_run_dir(value))
