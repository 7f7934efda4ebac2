"""`mns topic echo` prints what `ros2 topic echo` prints, byte for byte, for every message
type of the graph: against the output of the real rosidl_runtime_py recorded once
(scripts/make-echo-fixtures.py), and live against it where it is importable."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from mns_ros.graph import TOPICS
from mns_ros.ros.introspect import echo_text, rosidl_message_to_yaml, select_field
from mns_ros.ros.samples import ECHO_FIELDS, ECHO_OPTIONS, echo_sample

pytestmark = pytest.mark.unit

FIXTURE = Path(__file__).parent / "fixtures" / "echo" / "expected.json"
EXPECTED = json.loads(FIXTURE.read_text())["cases"]
TYPES = sorted({t.type for t in TOPICS.values()})
CASES = [(t, o) for t in TYPES for o in ECHO_OPTIONS]


def test_the_recorded_output_covers_every_type_and_option_of_the_graph():
    recorded = {k for k in EXPECTED if " --field " not in k}
    assert recorded == {f"{t} {o}" for t, o in CASES}, "run scripts/make-echo-fixtures.py"


@pytest.mark.parametrize(("type_name", "option"), CASES)
def test_echo_equals_rosidl_runtime_py(type_name, option):
    got = echo_text(echo_sample(type_name), **ECHO_OPTIONS[option], use_ros=False)
    assert got == EXPECTED[f"{type_name} {option}"]


@pytest.mark.parametrize(("type_name", "field"), ECHO_FIELDS)
def test_echo_of_a_field_equals_ros2_topic_echo_field(type_name, field):
    got = echo_text(echo_sample(type_name), field, truncate_length=128, use_ros=False)
    assert got == EXPECTED[f"{type_name} --field {field}"]


def test_a_byte_and_a_small_float_print_as_ros2cli_prints_them():
    diag = echo_text(echo_sample("diagnostic_msgs/msg/DiagnosticArray"), use_ros=False)
    assert '- level: "\\0"\n' in diag
    joints = echo_text(echo_sample("sensor_msgs/msg/JointState"), use_ros=False)
    assert "- 1.0e-05\n" in joints and "- 1.0e+20\n" in joints and "- .nan\n" in joints


@pytest.mark.skipif(rosidl_message_to_yaml() is None, reason="rosidl_runtime_py not importable")
@pytest.mark.parametrize(("type_name", "option"), CASES)
def test_echo_equals_the_live_rosidl_runtime_py(type_name, option):
    msg = echo_sample(type_name)
    kwargs = ECHO_OPTIONS[option]
    assert echo_text(msg, **kwargs, use_ros=False) == echo_text(msg, **kwargs, use_ros=True)


def test_a_field_that_does_not_exist_is_named():
    with pytest.raises(ValueError, match="JointState has no 'positon'"):
        select_field(echo_sample("sensor_msgs/msg/JointState"), "positon")
    with pytest.raises(ValueError, match="invalid field"):
        select_field(echo_sample("sensor_msgs/msg/JointState"), "..")
