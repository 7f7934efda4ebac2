"""Benchmarks, one module per ``mns bench NAME``.

A benchmark module ``mns_ros/bench/NAME.py`` defines
- ``run(args) -> dict``: measure and return the figures (JSON-ready: numbers, strings,
  lists, nested dicts); speed figures come with a baseline measured in the same run, so
  ratios, not absolute times, carry the meaning on a shared machine;
- optionally ``add_arguments(parser)`` for its own options, ``rows(result)`` returning
  ``(figure, value, note)`` string triples for the printed table (default: every key and
  value), and a module docstring whose first line is the help text.
A module is imported only when its benchmark runs (``mns bench`` reads the docstrings
from the source). ``run`` raises ValueError for a bad option (exit 2) and RuntimeError
for a run that failed (exit 1). Names starting with ``_`` are not benchmarks.
"""

__all__: list[str] = []  # benchmarks are run by name, not imported
