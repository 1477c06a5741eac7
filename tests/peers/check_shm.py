"""Subscribes to kpe_node's shared-memory frames through the example consumer
(examples/python/kpe_consumer.py: iceoryx2 from PyPI, numpy views of the sample), and checks
every frame against an f64 evaluation of SPEC §2-§3 made from the input log.

usage: check_shm.py INPUT.mcap SERVICE L DENSE_H DENSE_W EXPECTED_FRAMES
Prints "ready" once subscribed; exits non-zero on any mismatch or a missing frame.
"""

import math
import sys
import time
from pathlib import Path

import numpy as np
from mcap_ros2.reader import read_ros2_messages

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "examples" / "python"))
import iceoryx2 as iox2  # noqa: E402
from kpe_consumer import frame_arrays, open_subscriber  # noqa: E402
from ros_defs import Camera, box_of, sinusoids  # noqa: E402
import ctypes  # noqa: E402

import shm_spec_parser  # noqa: E402

TOL = 2e-6


def same_as_spec_reader(sample, h, a):
    """The example consumer's reading of a frame equals the SPEC-only reader's (raw bytes)."""
    header = ctypes.string_at(ctypes.addressof(h), shm_spec_parser.HEADER.size)
    spec = shm_spec_parser.parse(header, bytes(sample.payload().as_memory_view().cast("B")))
    for name in shm_spec_parser.NAMES:
        assert spec[name] == getattr(h, name), ("header", name, spec[name], getattr(h, name))
    rois = [tuple(r) for r in a["rois"].tolist()]
    assert rois == spec["rois"], "rois"
    for block in ("angles", "sparse", "dense"):
        assert a[block].ravel().tolist() == spec[block], block


def main():
    inp, service = sys.argv[1], sys.argv[2]
    L, DH, DW, expected = (int(x) for x in sys.argv[3:7])
    node, _svc, sub = open_subscriber(service, max_subscribers=8, buffer_size=64)
    print("ready", flush=True)

    infos, dets = {}, {}
    for m in read_ros2_messages(inp):
        key = (m.ros_msg.header.stamp.sec, m.ros_msg.header.stamp.nanosec)
        if m.channel.topic == "/camera/camera_info":
            infos[key] = m.ros_msg
        elif m.channel.topic == "/detections":
            dets[key] = m.ros_msg

    frames, checked, skipped, total = 0, 0, 0, 0
    seen = set()
    deadline = time.monotonic() + 120
    while frames < expected:
        if time.monotonic() > deadline:
            sys.exit(f"timed out with {frames} of {expected} frames")
        sample = sub.receive()
        if sample is None:
            node.wait(iox2.Duration.from_millis(2))
            continue
        h, a = frame_arrays(sample)
        same_as_spec_reader(sample, h, a)
        key = (h.stamp_sec, h.stamp_nanosec)
        assert h.sequence == frames, ("sequence", h.sequence, frames)
        assert key not in seen, "frame twice"
        seen.add(key)
        info, det = infos[key], dets[key]
        cam = Camera(info)
        assert (h.image_width, h.image_height) == (cam.w, cam.h)
        assert (h.fx, h.fy, h.cx, h.cy) == (cam.fx, cam.fy, cam.cx, cam.cy), "intrinsics"
        assert h.frame_id == det.header.frame_id.encode(), (h.frame_id, det.header.frame_id)
        assert (h.num_frequencies, h.encoding, h.flags, h.sparse_len) == (L, 0, 0, 20 * L)
        assert (h.dense_channels, h.dense_height, h.dense_width) == (4 * L, DH, DW)
        want = [(i, b) for i, b in ((i, box_of(d, cam.w, cam.h)) for i, d in enumerate(det.detections)) if b is not None]
        assert h.num_rois == len(want), (h.num_rois, len(want))
        total += len(want)
        for r, (i, (x0, y0, x1, y1, clipped)) in enumerate(want):
            rec = a["rois"][r]
            assert (rec["x_min"], rec["y_min"], rec["x_max"], rec["y_max"]) == (x0, y0, x1, y1), "box"
            assert (rec["flags"] & 1) == int(clipped) and rec["index"] == i
            pts = [((x0 + x1) / 2, (y0 + y1) / 2), (x0, y0), (x0, y1), (x1, y0), (x1, y1)]
            ang = [cam.angles(u, v) for u, v in pts]
            if any(x is None for x in ang):
                skipped += 1
                continue
            flat = [x for p in ang for x in p]
            assert np.max(np.abs(a["angles"][r].astype(np.float64).ravel() - flat)) <= TOL, "angles"
            sp = sinusoids(flat[:2], L) + sinusoids(flat[2:], L)
            assert np.max(np.abs(a["sparse"][r].astype(np.float64) - sp)) <= TOL, "sparse"
            dense = a["dense"][r]
            for ii in range(DH):
                for jj in range(DW):
                    p = cam.angles(x0 + (jj + 0.5) * (x1 - x0) / DW, y0 + (ii + 0.5) * (y1 - y0) / DH)
                    if p is None:
                        skipped += 1
                        continue
                    for k in range(L):
                        f = 2**k
                        ref = [math.sin(f * p[0]), math.cos(f * p[0]), math.sin(f * p[1]), math.cos(f * p[1])]
                        assert np.max(np.abs(dense[4 * k:4 * k + 4, ii, jj] - ref)) <= TOL, ("dense", key, r)
            checked += 1
        sample.delete()
        frames += 1
    # Every ROI is checked but those whose five points have no inverse (none, with the fold rule).
    assert total >= 30 and checked >= 0.9 * total, (checked, total)
    print(f"ok {frames} frames, {checked} of {total} ROIs against the f64 reference; {skipped} points beyond a fold skipped", flush=True)


if __name__ == "__main__":
    main()
