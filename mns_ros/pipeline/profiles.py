"""Training profiles: every parameter of levels 2-4 in one flat, named table.

``thesis`` is the thesis's set-up: MSOMs of Table 5.1 (300 epochs), maps and k-WTA of
Table 5.2 (F5 12x12, STSp 16x16, k = 16), sequence codes from the map's response after
the last step (5.1.2), BAL with lambda 0.2, n_H 240, phase 1 for 1,200 and phase 2 for
3,600 epochs, 50 nets for the statistics (5.3.2); STSa with the SOM rate 0.1, alpha_lat
0.5 and the thesis's "gamma = 0.01" read as the trade-off lambda (see mns_ros.models.som).

``faithful`` is ``thesis`` trained for fewer epochs and fewer BAL nets (the cost of
``quick``): the thesis's model at the demo's budget, the baseline ``quick`` is measured
against (docs/MIND.md).

``quick`` is the embedded default the demo and the live graph use; levels 2-4 finish
within minutes on two cores. It is ``faithful`` with three named changes, each measured
side by side with the faithful setting in docs/MIND.md and chosen on the train split
only:
- ``f5.response = stsp.response = "peak"``: a sequence's code is the k-WTA of each unit's
  smallest distance over the sequence (its peak activation), not of the distances after
  the last step (mns_ros.pipeline.inference.AreaCoder); with the last step the codes of
  one grasp type mostly coincide on our data (19 % distinct motor codes);
- STSp 24x24 instead of 16x16: the grasp type sits in small differences of the retina
  trajectories, and a 16x16 map trained on four perspectives does not resolve them;
- F5 16x16 instead of 12x12: distinct motor codes for every train instance;
- BAL for 1,200 + 400 epochs instead of 600 + 1,200: phase 1 for the thesis's 1,200
  epochs, which some seeds need on the robot dataset (patSucc B 0.83 after 400, 1.0 after
  1,200), and phase 2 shorter to stay near five minutes with the larger maps (patSucc B
  reaches 0.99 within ~300 epochs of phase 2).

Where the thesis gives no value, the choice is ours and is named here: the MSOM and STSa
neighbourhood widths (the grid's half size down to 0.5, linear), the STSa map size and
epochs, the held-out fraction, and the STSa motor input (``stsa_motor``: ``mirror``, the
F5 activity evoked by observation, as in the live graph; or ``motor``, the robot's own
motor code during training).

Named options for loose ends (issue 15), faithful by default: ``encoding.retina_fit``
(``all``: the retina range as the dataset holds it, fitted on every grasp including the
held-out ones; ``train``: refitted on the train split only, held-out values clipped),
``stsa.alpha_end`` (equal to ``stsa.alpha``: a constant SOM rate; smaller: the rate falls
linearly to it over training, the alpha(t) of eq. 3.25), ``bal.prune=motor`` (the other
reading of 5.3.1: only duplicate motor codes removed before BAL).

Names are ``area.parameter`` (``f5.gamma``, ``bal.phase2_epochs``); ``override`` takes
``NAME=VALUE`` strings, as ``mns train --set`` does.
"""

from __future__ import annotations

import copy
from typing import Any

PROFILES: dict[str, dict[str, Any]] = {}

PROFILES["thesis"] = {
    "level1.instances": 19,
    "level1.reach_episodes": 0,
    "level1.grasp_episodes": 0,
    "split.test_fraction": 0.25,
    "split.successful_only": True,
    "encoding.retina_fit": "all",
    "f5.rows": 12,
    "f5.cols": 12,
    "f5.alpha": 0.3,
    "f5.beta": 0.5,
    "f5.gamma": 0.02,
    "f5.epochs": 300,
    "f5.sigma_start": 6.0,
    "f5.sigma_end": 0.5,
    "f5.k": 16,
    "f5.response": "last",
    "stsp.rows": 16,
    "stsp.cols": 16,
    "stsp.alpha": 0.3,
    "stsp.beta": 0.7,
    "stsp.gamma": 0.1,
    "stsp.epochs": 300,
    "stsp.sigma_start": 8.0,
    "stsp.sigma_end": 0.5,
    "stsp.k": 16,
    "stsp.response": "last",
    "bal.n_h": 240,
    "bal.lam": 0.2,
    "bal.nets": 50,
    "bal.phase1_epochs": 1200,
    "bal.phase2_epochs": 3600,
    "bal.init": "fan_in_var",
    "bal.measure_every": 10,
    "bal.prune": "thesis",
    "stsa.rows": 12,
    "stsa.cols": 12,
    "stsa.alpha": 0.1,
    "stsa.alpha_end": 0.1,
    "stsa.alpha_lat": 0.5,
    "stsa.lam": 0.01,
    "stsa.epochs": 100,
    "stsa.sigma_start": 6.0,
    "stsa.sigma_end": 0.5,
    "stsa.k": 16,
    "stsa.normalize": "sum",
    "stsa.a_b": "receiving",
    "stsa.motor": "mirror",
    "stsa.motor_weight": 1.0,
}

PROFILES["faithful"] = dict(
    PROFILES["thesis"],
    **{
        "level1.instances": 20,
        "f5.epochs": 100,
        "stsp.epochs": 100,
        "bal.nets": 8,
        "bal.phase1_epochs": 600,
        "bal.phase2_epochs": 1200,
        "stsa.epochs": 40,
    },
)

PROFILES["quick"] = dict(
    PROFILES["faithful"],
    **{
        "f5.response": "peak",
        "stsp.response": "peak",
        "f5.rows": 16,
        "f5.cols": 16,
        "f5.sigma_start": 8.0,
        "stsp.rows": 24,
        "stsp.cols": 24,
        "stsp.sigma_start": 12.0,
        "bal.phase1_epochs": 1200,
        "bal.phase2_epochs": 400,
    },
)

CHOICES = {
    "encoding.retina_fit": ("all", "train"),
    "stsa.normalize": ("none", "sum"),
    "stsa.a_b": ("receiving", "winner"),
    "stsa.motor": ("mirror", "motor", "none"),
    "bal.init": ("fan_in", "input", "fan_in_var", "input_var"),
    "bal.prune": ("none", "thesis", "phase1", "motor"),
    "f5.response": ("last", "peak"),
    "stsp.response": ("last", "peak"),
}


def get(name: str) -> dict[str, Any]:
    """A copy of a profile's parameters; ValueError naming the known profiles."""
    if name not in PROFILES:
        raise ValueError(
            f"profile: unknown profile {name!r}; expected one of {', '.join(PROFILES)}"
        )
    return copy.deepcopy(PROFILES[name])


def _parse(name: str, text: str, like: Any) -> Any:
    if isinstance(like, bool):
        if text.lower() in ("1", "true", "yes", "on"):
            return True
        if text.lower() in ("0", "false", "no", "off"):
            return False
        raise ValueError(f"{name}: expected true or false, got {text!r}")
    if isinstance(like, int):
        try:
            return int(text)
        except ValueError:
            raise ValueError(f"{name}: expected an integer, got {text!r}") from None
    if isinstance(like, float):
        try:
            return float(text)
        except ValueError:
            raise ValueError(f"{name}: expected a number, got {text!r}") from None
    if name in CHOICES and text not in CHOICES[name]:
        raise ValueError(f"{name}: expected one of {', '.join(CHOICES[name])}, got {text!r}")
    return text


def override(params: dict[str, Any], assignments: list[str]) -> dict[str, Any]:
    """Apply ``NAME=VALUE`` strings to a copy of ``params``; ValueError naming a bad one."""
    out = dict(params)
    for item in assignments or ():
        if "=" not in item:
            raise ValueError(f"--set {item!r}: expected NAME=VALUE")
        name, text = item.split("=", 1)
        name = name.strip()
        if name not in out:
            raise ValueError(f"--set {name}: unknown parameter; known: {', '.join(sorted(out))}")
        out[name] = _parse(name, text.strip(), out[name])
    validate(out)
    return out


def validate(params: dict[str, Any]) -> None:
    """ValueError naming the first parameter outside its allowed range."""

    def need(name, ok, what):
        if not ok:
            raise ValueError(f"{name}: expected {what}, got {params[name]!r}")

    need("level1.instances", params["level1.instances"] >= 1, "a positive integer")
    for key in ("level1.reach_episodes", "level1.grasp_episodes"):
        need(key, params[key] >= 0, "an integer >= 0 (0: the body's default)")
    need("split.test_fraction", 0.0 <= params["split.test_fraction"] < 1.0, "a number in [0, 1)")
    for area in ("f5", "stsp", "stsa"):
        for key in ("rows", "cols", "epochs", "k"):
            need(f"{area}.{key}", params[f"{area}.{key}"] >= 1, "a positive integer")
        need(
            f"{area}.k",
            params[f"{area}.k"] <= params[f"{area}.rows"] * params[f"{area}.cols"],
            "at most rows x cols",
        )
    for key in (
        "bal.n_h",
        "bal.nets",
        "bal.phase1_epochs",
        "bal.phase2_epochs",
        "bal.measure_every",
    ):
        need(key, params[key] >= 1, "a positive integer")
    need("bal.lam", params["bal.lam"] > 0, "a positive number")
    need("stsa.alpha_end", params["stsa.alpha_end"] > 0, "a positive number")
    need("stsa.motor_weight", params["stsa.motor_weight"] > 0, "a positive number")
    for name, allowed in CHOICES.items():
        need(name, params[name] in allowed, f"one of {', '.join(allowed)}")
