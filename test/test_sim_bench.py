"""`mns bench sim` measures with the hand really holding the can (no timing asserted)."""

import argparse

import pytest

from mns_ros.bench import sim as bench_sim

pytestmark = pytest.mark.unit


def test_bench_sim_runs_with_the_hand_in_contact():
    parser = argparse.ArgumentParser()
    bench_sim.add_arguments(parser)
    result = bench_sim.run(parser.parse_args(["--seconds", "0.2", "--repeats", "1"]))
    for key in ("steps_per_s", "bare_steps_per_s", "realtime_factor", "overhead"):
        assert result[key] == result[key] and result[key] != 0  # finite, measured
    assert result["contacts_hand_object"] >= 2
    assert result["object_held"]
    assert result["realtime_factor"] == result["steps_per_s"] * result["timestep"]
