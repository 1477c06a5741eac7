"""The Ray example (examples/ray_replay.py) on a local cluster of two workers, on loopback:
each log of a folder is one task, and each output is the bytes `kpe_node replay` writes for
that log alone."""

import subprocess
import sys
from pathlib import Path

import pytest

import kpe_node

ray = pytest.importorskip("ray")
pytestmark = pytest.mark.skipif(not hasattr(kpe_node, "replay"), reason="built without the replay feature")
sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "examples"))
import ray_replay  # noqa: E402


def test_a_folder_of_logs_on_two_workers_equals_replays_one_at_a_time(kpe_bin, tmp_path):
    src = tmp_path / "logs"
    src.mkdir()
    want = {}
    for i, cam in enumerate(["kitti", "nyu", "fisheye", "binned"]):
        log = src / f"{cam}.mcap"
        subprocess.run([kpe_bin, "synth", "--out", str(log), "--camera", cam, "--frames", "40", "--seed", str(i)],
                       check=True, capture_output=True)
        alone = tmp_path / f"alone_{cam}.mcap"
        subprocess.run([kpe_bin, "replay", str(log), "--out", str(alone)], check=True, capture_output=True)
        want[log.name] = alone.read_bytes()
    ray.init(num_cpus=2, include_dashboard=False, _node_ip_address="127.0.0.1", log_to_driver=False)
    try:
        assert ray.cluster_resources().get("CPU") == 2.0
        summaries = ray_replay.encode_folder(str(src), str(tmp_path / "out"))
    finally:
        ray.shutdown()
    assert sorted(summaries) == sorted(want)
    for name, data in want.items():
        assert summaries[name]["frames_out"] == 40
        assert (tmp_path / "out" / name).read_bytes() == data, name
