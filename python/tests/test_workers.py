"""The objects work in worker processes made by fork or spawn (as PyTorch's DataLoader makes
them): no helper thread is alive across a fork, and the results are the parent's."""

import multiprocessing as mp

import numpy as np
import pytest

import kpe_node


def _encode(args):
    ctx_boxes = args
    cam = kpe_node.Camera([500.0, 0, 320.0, 0, 480.0, 240.0, 0, 0, 1], [0.1, -0.05, 0.0, 0.0, 0.01], "plumb_bob", 640, 480)
    enc = kpe_node.Encoder({"mode": "both", "dense.height": 32, "dense.width": 32})
    return enc.encode(cam, ctx_boxes)["dense"].tobytes()


@pytest.mark.parametrize("method", ["fork", "spawn"])
def test_workers_get_the_parent_s_bytes(method):
    boxes = np.array([[float(i), 10.0, 200.0 + i, 300.0] for i in range(40)])
    # A big frame first in the parent: the pipeline may use its second core for it.
    want = _encode(boxes)
    with mp.get_context(method).Pool(2) as pool:
        got = pool.map(_encode, [boxes] * 4)
    assert all(g == want for g in got)
