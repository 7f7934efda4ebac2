"""`mns train`, `mns evaluate`, `mns report` as a user runs them: one-line errors with exit
2 for bad input, and a trained run from a dataset file."""

from __future__ import annotations

import json

import numpy as np
import pytest
from test_pipeline_run import TINY

from mns_ros.data.synthetic import synthetic_dataset

pytestmark = [pytest.mark.unit, pytest.mark.slow]

SET = [a for item in TINY for a in ("--set", item)]


def one_line_error(proc, *fragments):
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    for f in fragments:
        assert f in lines[0], lines[0]


@pytest.fixture(scope="module")
def dataset_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("data") / "grasps.npz"
    synthetic_dataset(6, seed=0, spread=2.0).save(str(path))
    return path


def test_train_evaluate_report_from_a_dataset_file(mns, dataset_file, tmp_path):
    out = tmp_path / "run"
    proc = mns(
        "train",
        "--dataset",
        str(dataset_file),
        "--out",
        str(out),
        "--seed",
        "5",
        "--no-report",
        *SET,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    assert "phase 1 patSucc" in proc.stdout and "held-out recognition" in proc.stdout
    # into a pipe: the stage lines, no progress bars
    assert "mns train: level 2" in proc.stderr and "epoch/s" not in proc.stderr, proc.stderr
    man = json.loads((out / "run.json").read_text())
    assert man["seed"] == 5 and "--dataset" in man["command"] and man["dataset"]["kind"] == "file"
    assert len(man["dataset"]["sha256"]) == 64 and man["parameters"]["bal.phase1_epochs"] == 800
    proc = mns("evaluate", str(out))
    assert proc.returncode == 0 and "mirror (heldout, live net)" in proc.stdout, proc.stderr
    proc = mns("evaluate", str(out), "--json")
    m = json.loads(proc.stdout)
    assert set(m["mirror"]["heldout"]) >= {"0", "90", "180", "270"}
    proc = mns("report", str(out), timeout=120)
    assert proc.returncode == 0 and "fig5_19_bal_curves.png" in proc.stdout, proc.stderr
    # an existing run is not overwritten without --force
    proc = mns("train", "--dataset", str(dataset_file), "--out", str(out), "--quiet", *SET)
    one_line_error(proc, "exists and is not empty", "--force")


def test_bad_invocations_are_one_line_errors(mns, dataset_file, tmp_path):
    out = str(tmp_path / "r")
    one_line_error(
        mns("train", "--dataset", str(dataset_file), "--out", out, "--set", "bal.nope=1"),
        "--set bal.nope: unknown parameter",
    )
    one_line_error(
        mns("train", "--dataset", str(dataset_file), "--out", out, "--set", "bal.nets=many"),
        "bal.nets: expected an integer",
    )
    one_line_error(
        mns("train", "--dataset", str(dataset_file), "--out", out, "--set", "stsa.motor=eyes"),
        "stsa.motor: expected one of mirror, motor, none",
    )
    one_line_error(
        mns("train", "--dataset", str(dataset_file), "--out", out, "--set", "f5.k=500"),
        "f5.k: expected at most rows x cols",
    )
    one_line_error(
        mns("train", "--dataset", str(tmp_path / "none.npz"), "--out", out), "no such file"
    )
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"junk")
    one_line_error(
        mns("train", "--dataset", str(junk), "--out", out),
        str(junk),
        "not a readable grasp_dataset",
    )
    few = synthetic_dataset(1, seed=0)
    few.save(str(tmp_path / "few.npz"))
    one_line_error(
        mns("train", "--dataset", str(tmp_path / "few.npz"), "--out", out),
        "1 successful instance(s) of the power grasp",
    )
    one_line_error(mns("evaluate", str(tmp_path / "nowhere")), "not a run directory")
    one_line_error(mns("report", str(tmp_path)), "missing run.json")


def test_levels_2_to_4_train_from_an_imported_csv_dataset_alone(mns, tmp_path):
    """A dataset that exists only as CSV files (mns dataset export/import, the body's one
    CSV format) trains a run whose dataset equals the CSV's content."""
    from mns_ros.data import csv_io

    ds = synthetic_dataset(6, seed=0, spread=2.0)
    csv_io.export_csv(ds, str(tmp_path / "csv"))
    out = tmp_path / "run"
    proc = mns(
        "train",
        "--csv",
        str(tmp_path / "csv"),
        "--out",
        str(out),
        "--quiet",
        "--no-report",
        *SET,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    man = json.loads((out / "run.json").read_text())
    assert man["dataset"]["kind"] == "csv" and len(man["dataset"]["sha256"]) == 64
    from mns_ros.pipeline.rundir import RunDir

    got = RunDir(out).validate().dataset()
    assert len(got) == len(ds)
    for a, b in zip(got.motor, ds.motor):
        np.testing.assert_array_equal(a, b)
    (tmp_path / "csv" / "motor.csv").write_text("sequence,grasp\n")
    one_line_error(
        mns("train", "--csv", str(tmp_path / "csv"), "--out", str(tmp_path / "r2")), "motor.csv"
    )


def _write_grasp_bag(path, ds, encoding):
    """The robot's grasps of ``ds`` as the live graph publishes them (GraspEvent START, per
    step JointState in radians and four Keypoints with retina values, GraspEvent END)."""
    from builtin_interfaces.msg import Time
    from mns_msgs.msg import GraspEvent, Keypoints
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Header

    from mns_ros.bags.writer import BagWriter
    from mns_ros.ros.introspect import type_string

    lo, hi = encoding.joint_range[:, 0], encoding.joint_range[:, 1]
    w = BagWriter(path).open()
    t = 1_000_000_000

    def put(topic, msg):
        if topic not in w.connections:
            w.add_topic(topic, type_string(type(msg)))
        w.write(topic, t, serialize_message(msg))

    def stamp():
        return Header(stamp=Time(sec=t // 1_000_000_000, nanosec=t % 1_000_000_000))

    for i in range(len(ds)):
        seq = i + 1
        ev = dict(
            grasp=int(ds.grasp[i]), actor=GraspEvent.ACTOR_SELF, perspective=0, sequence_id=seq
        )
        put(
            "/mns/grasp_event",
            GraspEvent(header=stamp(), phase=GraspEvent.PHASE_START, steps=0, success=False, **ev),
        )
        t += 1_000_000
        for s, m in enumerate(ds.motor[i]):
            q = (m.astype(np.float64) + 1) / 2 * (hi - lo) + lo
            put(
                "/joint_states",
                JointState(header=stamp(), name=list(encoding.joint_names), position=q.tolist()),
            )
            for k, p in enumerate((0, 90, 180, 270)):
                put(
                    "/stsp/input",
                    Keypoints(
                        header=stamp(),
                        actor=Keypoints.ACTOR_SELF,
                        perspective=p,
                        sequence_id=seq,
                        step=s,
                        retina=ds.visual[i][k][s].tolist(),
                    ),
                )
            t += 40_000_000
        put(
            "/mns/grasp_event",
            GraspEvent(
                header=stamp(),
                phase=GraspEvent.PHASE_END,
                steps=len(ds.motor[i]),
                success=True,
                **ev,
            ),
        )
        t += 40_000_000
    w.close()


def test_train_from_bags_of_own_grasps(mns, dataset_file, tmp_path):
    """mns train --from-bag: the recorded grasps become the run's dataset, rescaled with the
    encoding of the run the graph used."""
    from mns_ros.data.dataset import GraspDataset
    from mns_ros.pipeline.inference import Encoding
    from mns_ros.pipeline.rundir import RunDir

    ds = GraspDataset.load(str(dataset_file))
    enc_run = tmp_path / "enc"
    enc_run.mkdir()
    (enc_run / "encoding.json").write_text(json.dumps(Encoding.from_dataset(ds).to_json()))
    _write_grasp_bag(tmp_path / "bag", ds, Encoding.from_dataset(ds))
    out = tmp_path / "run"
    proc = mns(
        "train",
        "--from-bag",
        str(tmp_path / "bag"),
        "--encoding",
        str(enc_run),
        "--out",
        str(out),
        "--quiet",
        "--no-report",
        *SET,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    run = RunDir(out).validate()
    assert run.manifest()["dataset"]["kind"] == "bags"
    got = run.dataset()
    assert list(got.grasp) == list(ds.grasp)
    for a, b in zip(got.motor, ds.motor):
        np.testing.assert_allclose(a, b, atol=1e-5)
    one_line_error(
        mns(
            "train",
            "--from-bag",
            str(tmp_path / "nobag"),
            "--encoding",
            str(enc_run),
            "--out",
            str(tmp_path / "r2"),
        ),
        "no such bag",
    )
    one_line_error(
        mns(
            "train",
            "--from-bag",
            str(tmp_path / "bag"),
            "--encoding",
            str(tmp_path),
            "--out",
            str(tmp_path / "r2"),
        ),
        "--encoding",
        "encoding.json",
    )
