"""Decodes kpe_node's replay output with mcap-ros2-support (from the file's own schemas) and
with rosbags (AnyReader), and checks every ROI against an f64 evaluation of SPEC §2-§3 made
from the input file.

usage: check_replay.py INPUT.mcap OUTPUT.mcap L DENSE_H DENSE_W
"""

import math
import sys
from pathlib import Path

import numpy as np
from mcap_ros2.reader import read_ros2_messages
from rosbags.highlevel import AnyReader

from ros_defs import Camera, box_of, sinusoids

TOL = 2e-6


def stamp_key(h):
    return (h.stamp.sec, h.stamp.nanosec)


def main():
    inp, out, L, DH, DW = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5])
    infos, dets = {}, {}
    for m in read_ros2_messages(inp):
        if m.channel.topic == "/camera/camera_info":
            infos[stamp_key(m.ros_msg.header)] = m.ros_msg
        elif m.channel.topic == "/detections":
            dets[stamp_key(m.ros_msg.header)] = m.ros_msg

    by_mcap = {stamp_key(m.ros_msg.header): m.ros_msg for m in read_ros2_messages(out, topics=["/kpe/encodings"])}
    by_rosbags = {}
    with AnyReader([Path(out)]) as r:
        conns = [c for c in r.connections if c.topic == "/kpe/encodings"]
        assert conns and conns[0].msgtype == "kpe_msgs/msg/RoiEncodingArray", conns
        for conn, _, raw in r.messages(connections=conns):
            msg = r.deserialize(raw, conn.msgtype)
            by_rosbags[stamp_key(msg.header)] = msg
    assert set(by_mcap) == set(by_rosbags), "decoders disagree on the frames"

    checked = skipped_points = frames = total = 0
    for key, det in dets.items():
        info = infos[key]
        if info.k[0] == 0:
            assert key not in by_mcap, "a frame with an uncalibrated camera was encoded"
            continue
        frames += 1
        cam = Camera(info)
        want = [(i, d, box_of(d, cam.w, cam.h)) for i, d in enumerate(det.detections)]
        want = [(i, d, b) for i, d, b in want if b is not None]
        for decoded in (by_mcap[key], by_rosbags[key]):
            assert (decoded.image_width, decoded.image_height) == (cam.w, cam.h)
            assert (decoded.fx, decoded.fy, decoded.cx, decoded.cy) == (cam.fx, cam.fy, cam.cx, cam.cy), "intrinsics"
            assert decoded.num_frequencies == L and decoded.encoding == "kpe" and decoded.dense_layout == "chw"
            assert decoded.distortion_model == (info.distortion_model if cam.d else "")
            assert len(decoded.rois) == len(want), (len(decoded.rois), len(want))
            total += len(want)
            for roi, (i, d, (x0, y0, x1, y1, clipped)) in zip(decoded.rois, want):
                assert roi.id == (d.id or str(i)), (roi.id, d.id, i)
                assert (roi.x_min, roi.y_min, roi.x_max, roi.y_max) == (x0, y0, x1, y1), "box"
                assert roi.clipped == clipped
                pts = [((x0 + x1) / 2, (y0 + y1) / 2), (x0, y0), (x0, y1), (x1, y0), (x1, y1)]
                ang = [cam.angles(u, v) for u, v in pts]
                if any(a is None for a in ang):
                    skipped_points += 1
                    continue
                flat = [x for a in ang for x in a]
                got = np.asarray(roi.angles, dtype=np.float64)
                assert np.max(np.abs(got - flat)) <= TOL, ("angles", got, flat)
                sp = sinusoids(flat[:2], L) + sinusoids(flat[2:], L)
                assert np.max(np.abs(np.asarray(roi.sparse, dtype=np.float64) - sp)) <= TOL, "sparse"
                assert (roi.dense_channels, roi.dense_height, roi.dense_width) == (4 * L, DH, DW)
                dense = np.asarray(roi.dense, dtype=np.float64).reshape(4 * L, DH, DW)
                for ii in range(DH):
                    for jj in range(DW):
                        a = cam.angles(x0 + (jj + 0.5) * (x1 - x0) / DW, y0 + (ii + 0.5) * (y1 - y0) / DH)
                        if a is None:
                            skipped_points += 1
                            continue
                        for k in range(L):
                            f = 2**k
                            ref = [math.sin(f * a[0]), math.cos(f * a[0]), math.sin(f * a[1]), math.cos(f * a[1])]
                            assert np.max(np.abs(dense[4 * k:4 * k + 4, ii, jj] - ref)) <= TOL, ("dense", key, roi.id)
                checked += 1
    assert frames >= 10 and total >= 60 and checked >= 0.9 * total, (frames, checked, total)
    print(f"ok {frames} frames, {checked} of {total} ROI checks (ROIs x 2 decoders) against the f64 reference; {skipped_points} skipped for points beyond a fold")


if __name__ == "__main__":
    main()
