"""`mns bench core`: every documented figure is produced, positive, and printed; the
ratios are consistent with the figures (no timing thresholds: speed is not a test)."""

from __future__ import annotations

import json

import pytest

pytestmark = [pytest.mark.unit, pytest.mark.slow]

KEYS = (
    "msom_16x16x40_steps_per_s",
    "msom_12x12x16_steps_per_s",
    "msom_reference_steps_per_s",
    "bal_presentations_per_s",
    "bal_gflops",
    "numpy_matvec_gflops",
    "numpy_gemm_gflops",
    "bal_robotic_schedule_s",
    "msom_online_step_us",
)


def test_bench_core_reports_every_figure(mns):
    res = mns("bench", "core", "--seconds", "0.05", "--nets", "2", "--json", timeout=300)
    assert res.returncode == 0, res.stderr
    out = res.stdout.strip().splitlines()
    r = json.loads(out[-1])
    for key in KEYS:
        assert r[key] > 0, key
    assert r["msom_speedup_vs_reference"] == pytest.approx(
        r["msom_16x16x40_steps_per_s"] / r["msom_reference_steps_per_s"]
    )
    assert r["bal_vs_numpy_matvec"] == pytest.approx(r["bal_gflops"] / r["numpy_matvec_gflops"])
    assert r["bal_robotic_schedule_presentations"] == 2 * (29 * 1200 + 116 * 3600)
    assert any(line.startswith("BAL robotic schedule") for line in out)
    assert any(line.startswith("MSOM 16x16x40 training") for line in out)


def test_bench_lists_benchmarks_and_rejects_bad_options(mns):
    res = mns("bench", "--help")
    assert res.returncode == 0 and "core" in res.stdout
    res = mns("bench", "core", "--seconds", "0")
    assert res.returncode == 2 and "--seconds: expected a positive number" in res.stderr
    res = mns("bench", "nosuch")
    assert res.returncode == 2 and "invalid choice" in res.stderr
