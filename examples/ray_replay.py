"""Encodes a folder of logs on Ray, one log per task: each output is the bytes a single
`kpe_node replay` of that log writes (the tasks run the command's own code through the
package's `replay`, built with its `replay` feature).

usage: python examples/ray_replay.py IN_DIR OUT_DIR [PARAMS.yaml]
       (a local cluster of two workers on loopback unless RAY_ADDRESS names one)
"""

import sys
from pathlib import Path

import ray

import kpe_node


@ray.remote
def replay_log(input_path, output_path, params_file):
    return kpe_node.replay(input_path, output_path, params_file=params_file)


def encode_folder(in_dir, out_dir, params_file=None):
    """Replays every *.mcap of `in_dir` into `out_dir` (same names); returns the counters."""
    logs = sorted(Path(in_dir).glob("*.mcap"))
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    tasks = [replay_log.remote(str(p), str(Path(out_dir) / p.name), params_file) for p in logs]
    return dict(zip((p.name for p in logs), ray.get(tasks)))


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    # Loopback only: a local cluster needs no real interface.
    ray.init(num_cpus=2, include_dashboard=False, _node_ip_address="127.0.0.1")
    for name, summary in encode_folder(*sys.argv[1:4]).items():
        print(f"{name}: {summary['frames_out']} frames, {summary['rois_encoded']} ROIs")


if __name__ == "__main__":
    main()
