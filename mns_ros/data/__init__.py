"""Grasp sequence datasets: the container (GraspDataset), CSV export and import, statistics,
synthetic datasets."""

from .._lazy import exports

_NAMES = {
    "GraspDataset": ".dataset",
    "to_unit": ".dataset",
    "export_csv": ".csv_io",
    "import_csv": ".csv_io",
    "CsvFormatError": ".csv_io",
    "dataset_stats": ".stats",
    "synthetic_dataset": ".synthetic",
}
__all__ = sorted(_NAMES)
__getattr__, __dir__ = exports(__name__, _NAMES)
