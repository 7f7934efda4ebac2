"""Parameters files checked against the graph declaration (issue 14, item 9): unknown node
sections and parameters are errors naming them, and every malformed file - a top-level
list, a section without ros__parameters, a YAML syntax error, a bad value - is one line
and exit status 2, from `mns up` and from a node alike."""

from __future__ import annotations

import subprocess
import sys

import pytest
import yaml

from mns_ros.params_file import ParamsFileError, check_params_file, check_params_text
from mns_ros.paths import default_params_file

SHIPPED = default_params_file()


@pytest.mark.unit
def test_the_shipped_file_passes():
    check_params_file(SHIPPED)


@pytest.mark.unit
@pytest.mark.parametrize(
    "text",
    [
        "/**/f5:\n  ros__parameters:\n    max_steps: 300\n",
        "f5:\n  ros__parameters:\n    max_steps: 300\n",
        "/robot1/f5:\n  ros__parameters:\n    max_steps: 300\n",
        "robot1:\n  f5:\n    ros__parameters:\n      max_steps: 300\n",
        "/**:\n  ros__parameters:\n    use_sim_time: true\n    run_dir: ''\n",
        "/**/st*:\n  ros__parameters:\n    run_dir: ''\n",
    ],
    ids=["any-ns", "bare", "namespaced", "nested", "wildcard", "glob"],
)
def test_every_ros_form_of_a_section_is_taken(text):
    check_params_text(text)


@pytest.mark.unit
@pytest.mark.parametrize(
    "text, says",
    [
        ("/f6:\n  ros__parameters:\n    seed: 1\n", "unknown node section '/f6'"),
        ("/f5:\n  ros__parameters:\n    max_stepz: 1\n", "unknown parameter 'max_stepz'"),
        ("/**:\n  ros__parameters:\n    colour: red\n", "unknown parameter 'colour'"),
        ("- /f5\n- /stsp\n", "the top level must be a mapping"),
        ("/f5:\n  max_steps: 300\n", "section '/f5' has no ros__parameters"),
        ("robot1:\n  f5: {}\n", "section 'robot1' has no ros__parameters"),
        ("/f5: 3\n", "section '/f5' is a number, not a mapping with ros__parameters"),
        ("/f5:\n  ros__parameters: [1]\n", "ros__parameters is a list"),
        ("/f5:\n  ros__parameters:\n    max_steps: [1\n", "not valid YAML"),
        ("/f5:\n  ros__parameters:\n    max_steps: 0\n", "out of range, allowed 1 .. 100000"),
        ("/f5:\n  ros__parameters:\n    end_timeout: 3\n", "must be a floating-point"),
        ("/f5:\n  ros__parameters:\n    learning: yes please\n", "must be true or false"),
        ("/stsa:\n  ros__parameters:\n    recognize_from: eyes\n", "allowed one of mirror"),
        ("", "is empty"),
    ],
)
def test_a_malformed_file_is_one_line_naming_the_problem(text, says):
    with pytest.raises(ParamsFileError) as e:
        check_params_text(text, "p.yaml")
    assert says in str(e.value)
    assert "\n" not in str(e.value) and str(e.value).startswith("parameters file p.yaml")


def _bad_files(tmp_path):
    shipped = yaml.safe_load(open(SHIPPED))
    unknown = dict(shipped, **{"/**/f6": {"ros__parameters": {"seed": 1}}})
    bad_param = yaml.safe_load(open(SHIPPED))
    bad_param["/**/camera"]["ros__parameters"]["max_stepz"] = 3
    cases = {
        "unknown_node": (yaml.safe_dump(unknown), "unknown node section '/**/f6'"),
        "unknown_param": (yaml.safe_dump(bad_param), "unknown parameter 'max_stepz'"),
        "list": ("- 1\n- 2\n", "top level must be a mapping"),
        "no_params": ("/camera:\n  max_steps: 3\n", "section '/camera' has no ros__parameters"),
        "syntax": ("/camera:\n  ros__parameters: {max_steps: 3\n", "not valid YAML"),
        "value": ("/camera:\n  ros__parameters:\n    max_steps: -1\n", "out of range"),
    }
    for name, (text, says) in cases.items():
        path = tmp_path / f"{name}.yaml"
        path.write_text(text)
        yield name, path, says


@pytest.mark.unit
def test_mns_up_refuses_a_bad_file_with_one_line_and_status_2(mns, tmp_path):
    for name, path, says in _bad_files(tmp_path):
        res = mns("up", "--params-file", str(path))
        err = res.stderr.strip()
        assert res.returncode == 2, (name, res.stdout, err)
        assert says in err and len(err.splitlines()) == 1, (name, err)


@pytest.mark.graph
def test_a_node_refuses_a_bad_file_with_one_line_and_status_2(tmp_path):
    """Before it joins any ROS graph: the file is checked before rclpy reads it."""
    for name, path, says in _bad_files(tmp_path):
        res = subprocess.run(
            [sys.executable, "-m", "mns_ros.nodes", "camera", "--ros-args"]
            + ["-r", "__node:=camera", "--params-file", str(path)],
            capture_output=True,
            text=True,
            timeout=120,
        )
        err = res.stderr.strip()
        assert res.returncode == 2, (name, res.stdout, err)
        assert says in err and len(err.splitlines()) == 1, (name, err)
        assert err.startswith("[camera] cannot start: parameters file"), err
