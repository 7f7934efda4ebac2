"""Benchmarks: `mns bench NAME` runs mns_ros.bench.NAME (add_arguments(parser), run(args) -> dict)."""
