"""The MCAP log of a run (written by the Rust simulator) is read by the official Python `mcap` reader."""

import json
import math
from pathlib import Path

from mcap.reader import make_reader

import taskspace as ts


def write_log(tmp_path: Path, law: str, **options) -> Path:
    path = tmp_path / "run.mcap"
    ts.simulate(law, mcap=str(path), **options)
    return path


def test_the_official_reader_reads_every_channel(tmp_path):
    path = write_log(tmp_path, "acc2", condition="ideal", period=2.0)
    with path.open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None, "the file has its summary section: it was finished"
        channels = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
        assert channels == {
            "/joint_state": "taskspace.JointState",
            "/task": "taskspace.TaskState",
            "/torque": "taskspace.Torque",
            "/tf": "foxglove.FrameTransform",
            "/scene/robot": "foxglove.SceneUpdate",
            "/scene/skeleton": "foxglove.SceneUpdate",
            "/scene/task": "foxglove.SceneUpdate",
        }
        counts = {topic: 0 for topic in channels}
        last_task = None
        for _schema, channel, message in reader.iter_messages():
            counts[channel.topic] += 1
            body = json.loads(message.data)
            if channel.topic == "/task":
                last_task = body
            if channel.topic == "/joint_state":
                assert len(body["q"]) == len(body["name"]) == len(body["q_measured"]) == len(body["v_measured"]) == 7
            if channel.topic == "/tf":
                r = body["rotation"]
                assert abs(r["x"] ** 2 + r["y"] ** 2 + r["z"] ** 2 + r["w"] ** 2 - 1.0) < 1e-9
        # 2 s ramp + 2 cycles of 2 s at 500 Hz, one message per step on the state channels.
        assert counts["/joint_state"] == counts["/task"] == counts["/torque"] == 3001
        assert counts["/tf"] > 0 and counts["/tf"] % 9 == 0  # the default arm has 9 links
        assert abs(last_task["t"] - 6.0) < 1e-9
        assert last_task["error_norm"] < 0.05
        metadata = list(reader.iter_metadata())
        assert [m.name for m in metadata] == ["taskspace.run"]
        config = json.loads(metadata[0].metadata["config"])
        assert config["law"] == "acc2"


def test_a_diverging_run_leaves_a_readable_log(tmp_path):
    # A task stiffness far beyond what 500 Hz control and a 5 ms valve lag can hold: the run diverges.
    path = write_log(tmp_path, "khatib", condition="hydraulic", period=2.0, gains={"kp": 4e5, "kd": 2 * math.sqrt(4e5)})
    with path.open("rb") as f:
        reader = make_reader(f)
        assert reader.get_summary() is not None
        assert sum(1 for _ in reader.iter_messages(topics=["/task"])) > 0
