"""The profiles: ``thesis`` holds the thesis's parameters, ``faithful`` is the same model
at a smaller budget, ``quick`` differs from ``faithful`` in exactly the named changes that
docs/MIND.md measures side by side."""

from __future__ import annotations

import pytest

from mns_ros.pipeline import profiles

pytestmark = pytest.mark.unit

BUDGET = {
    "level1.instances",
    "f5.epochs",
    "stsp.epochs",
    "bal.nets",
    "bal.phase1_epochs",
    "bal.phase2_epochs",
    "stsa.epochs",
}
QUICK_CHANGES = {
    "f5.response",
    "stsp.response",
    "f5.rows",
    "f5.cols",
    "f5.sigma_start",
    "stsp.rows",
    "stsp.cols",
    "stsp.sigma_start",
    "bal.phase1_epochs",
    "bal.phase2_epochs",
}


def _diff(a, b):
    return {k for k in a if a[k] != b[k]}


def test_thesis_profile_is_the_thesis():
    t = profiles.get("thesis")
    assert (t["f5.rows"], t["f5.cols"], t["stsp.rows"], t["stsp.cols"]) == (
        12,
        12,
        16,
        16,
    )  # Table 5.2
    assert t["f5.k"] == t["stsp.k"] == 16 and t["f5.response"] == t["stsp.response"] == "last"
    assert (t["f5.alpha"], t["f5.beta"], t["f5.gamma"], t["f5.epochs"]) == (
        0.3,
        0.5,
        0.02,
        300,
    )  # Table 5.1
    assert (t["stsp.alpha"], t["stsp.beta"], t["stsp.gamma"], t["stsp.epochs"]) == (
        0.3,
        0.7,
        0.1,
        300,
    )
    assert (t["bal.n_h"], t["bal.lam"], t["bal.nets"]) == (240, 0.2, 50)  # 5.3.2
    assert (t["bal.phase1_epochs"], t["bal.phase2_epochs"]) == (1200, 3600)
    assert (t["stsa.alpha"], t["stsa.alpha_lat"], t["stsa.lam"]) == (0.1, 0.5, 0.01)  # 5.3.3


def test_faithful_is_the_thesis_on_a_budget_and_quick_names_its_changes():
    t, f, q = (profiles.get(n) for n in ("thesis", "faithful", "quick"))
    assert set(t) == set(f) == set(q)
    assert _diff(t, f) <= BUDGET
    assert _diff(f, q) == QUICK_CHANGES
    assert q["f5.response"] == q["stsp.response"] == "peak"


def test_response_is_a_checked_choice():
    with pytest.raises(ValueError, match="f5.response: expected one of last, peak"):
        profiles.override(profiles.get("quick"), ["f5.response=mean"])
    assert (
        profiles.override(profiles.get("quick"), ["stsp.response=last"])["stsp.response"] == "last"
    )
