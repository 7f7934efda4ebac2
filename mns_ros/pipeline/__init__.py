"""Offline work: dataset generation (level 1), training levels 2-4 into run directories,
evaluation, reports, the thesis's BAL experiments, and the inference objects (Mind) the
live nodes share."""

from .._lazy import exports

_NAMES = {
    "RunDir": ".rundir",
    "RunDirError": ".rundir",
    "Mind": ".inference",
    "AreaCoder": ".inference",
    "Encoding": ".inference",
    "Readout": ".inference",
    "train_run": ".train",
    "TrainError": ".train",
    "evaluate_run": ".evaluate",
    "write_report": ".report",
    "plumbing_run": ".plumbing",
    "run_experiment": ".experiments",
    "run_study": ".study",
    "StudyError": ".study",
}
__all__ = sorted(_NAMES)
__getattr__, __dir__ = exports(__name__, _NAMES)
