"""Everything that lists the graph's nodes, parameters or topics agrees with the one
declaration (mns_ros/graph.py): the installed console scripts, config/mns.yaml, the
README's tables, the topics `mns demo --record` keeps and the client subscribes to."""

from __future__ import annotations

import importlib
from importlib.metadata import entry_points
from pathlib import Path

import pytest
import yaml

from mns_ros.graph import GRAPH, TOPICS, console_scripts, markdown, params_key, topics_of
from mns_ros.paths import default_params_file

pytestmark = pytest.mark.unit
ROOT = Path(__file__).resolve().parents[1]


def test_console_scripts_are_the_declared_ones():
    installed = {
        e.name: e.value
        for e in entry_points(group="console_scripts")
        if e.value.startswith("mns_ros.")
    }
    declared = dict(line.split(" = ") for line in console_scripts())
    assert installed == declared
    for target in declared.values():  # every entry point exists
        module, func = target.split(":")
        assert callable(getattr(importlib.import_module(module), func)), target


def test_params_file_sets_exactly_the_declared_parameters():
    data = yaml.safe_load(open(default_params_file()))
    # keyed /**/NODE: the parameters apply in any namespace
    assert set(data) == {params_key(s.name) for s in GRAPH}
    for spec in GRAPH:
        assert data[params_key(spec.name)]["ros__parameters"] == spec.defaults(), spec.name


def test_readme_tables_are_generated_from_the_declaration():
    text = (ROOT / "README.md").read_text()
    block = text.split("<!-- graph:begin -->")[1].split("<!-- graph:end -->")[0]
    assert block.strip() == markdown(), "run: python -m mns_ros.graph --update-readme README.md"


def test_every_declared_topic_is_published_or_read_by_a_node():
    used = {t for s in GRAPH for t in (*s.inputs, *s.outputs)} | {"/diagnostics"}
    assert used == set(TOPICS)
    inputs = {t for s in GRAPH for t in s.inputs}
    outputs = {t for s in GRAPH for t in s.outputs}
    assert inputs <= outputs, f"read but published by no node: {inputs - outputs}"


def test_recorded_and_watched_topics_come_from_the_declaration():
    from mns_ros.client import CODE_TOPICS
    from mns_ros.client.demo import RECORD_TOPICS

    record = {t.name for t in topics_of(record_only=True)}
    assert set(RECORD_TOPICS) == record
    assert not any(TOPICS[t].type == "sensor_msgs/msg/Image" for t in record)  # recomputable
    assert set(CODE_TOPICS) <= record
