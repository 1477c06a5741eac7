"""`kpe_node.replay` writes the very bytes `kpe_node replay` writes, and `read_encodings`
reads them as mcap-ros2-support decodes them (the package built with its `replay` feature)."""

import subprocess

import numpy as np
import pytest

import kpe_node
from mcap_ros2.reader import read_ros2_messages

pytestmark = pytest.mark.skipif(not hasattr(kpe_node, "replay"), reason="built without the replay feature")

PARAMS = {"mode": "both", "dense.height": 3, "dense.width": 2, "num_frequencies": 2}


def test_replay_writes_the_command_s_bytes_and_reads_back(kpe_bin, tmp_path):
    log = tmp_path / "in.mcap"
    subprocess.run([kpe_bin, "synth", "--out", str(log), "--camera", "nyu", "--frames", "30"], check=True, capture_output=True)
    cli = tmp_path / "cli.mcap"
    args = [kpe_bin, "replay", str(log), "--out", str(cli), "--ros-args"]
    for k, v in PARAMS.items():
        args += ["-p", f"{k}:={v}"]
    subprocess.run(args, check=True, capture_output=True)
    ours = tmp_path / "py.mcap"
    summary = kpe_node.replay(str(log), str(ours), PARAMS)
    assert summary["frames_out"] == 30 and summary["stopped_early"] is None
    assert ours.read_bytes() == cli.read_bytes()
    frames = kpe_node.read_encodings(str(ours))
    want = [m.ros_msg for m in read_ros2_messages(str(ours), topics=["/kpe/encodings"])]
    assert len(frames) == len(want) == 30
    for got, msg in zip(frames, want):
        assert got["stamp"] == (msg.header.stamp.sec, msg.header.stamp.nanosec)
        assert got["sparse"].shape == (len(msg.rois), 40)
        for j, roi in enumerate(msg.rois):
            assert np.array_equal(got["angles"][j], np.asarray(roi.angles, dtype=np.float32))
            assert np.array_equal(got["dense"][j], np.asarray(roi.dense, dtype=np.float32))


def test_replay_errors_are_one_line_exceptions(tmp_path):
    with pytest.raises(RuntimeError, match="missing.mcap"):
        kpe_node.replay(str(tmp_path / "missing.mcap"), str(tmp_path / "o.mcap"))
    with pytest.raises(ValueError, match="num_frequencies"):
        kpe_node.replay(str(tmp_path / "missing.mcap"), str(tmp_path / "o.mcap"), {"num_frequencies": 0})
