"""The replay benchmark's baseline: the same work as `kpe_node replay --no-passthrough` for
sparse KPE, in Python with mcap-ros2-support and vectorised numpy. Prints JSON with its time.

usage: replay_baseline.py INPUT.mcap OUTPUT.mcap
"""

import json
import sys
import time

import numpy as np
from mcap_ros2.reader import read_ros2_messages
from mcap_ros2.writer import Writer

ROI = """string id
float64 x_min
float64 y_min
float64 x_max
float64 y_max
bool clipped
float32[] angles
float32[] sparse
uint32 dense_channels
uint32 dense_height
uint32 dense_width
float32[] dense
sensor_msgs/Image crop
"""
SEP = "=" * 80 + "\n"
SCHEMA = (
    "std_msgs/Header header\nuint32 image_width\nuint32 image_height\nfloat64 fx\nfloat64 fy\nfloat64 cx\nfloat64 cy\n"
    "string distortion_model\nstring encoding\nstring dense_layout\nuint8 num_frequencies\nRoiEncoding[] rois\n"
    + SEP + "MSG: kpe_msgs/RoiEncoding\n" + ROI
    + SEP + "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n"
    + SEP + "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
    + SEP + "MSG: sensor_msgs/Image\nstd_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\n"
    "uint8 is_bigendian\nuint32 step\nuint8[] data\n"
)
L = 4
EMPTY_IMAGE = {"header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""}, "height": 0, "width": 0,
               "encoding": "", "is_bigendian": 0, "step": 0, "data": b""}


def sparse_kpe(boxes, fx, fy, cx, cy):
    """boxes: (N, 4) x0 y0 x1 y1 -> angles (N, 10), sparse (N, 20 L)."""
    x0, y0, x1, y1 = boxes.T
    u = np.stack([(x0 + x1) / 2, x0, x0, x1, x1], axis=1)
    v = np.stack([(y0 + y1) / 2, y0, y1, y0, y1], axis=1)
    ang = np.empty((len(boxes), 10))
    ang[:, 0::2] = np.arctan((u - cx) / fx)
    ang[:, 1::2] = np.arctan((v - cy) / fy)
    f = (2.0 ** np.arange(L))[None, :, None]
    def sc(a):
        x = f * a[:, None, :]
        return np.stack([np.sin(x), np.cos(x)], axis=-1).reshape(len(a), -1)
    return ang.astype(np.float32), np.concatenate([sc(ang[:, :2]), sc(ang[:, 2:])], axis=1).astype(np.float32)


def main():
    start = time.perf_counter()
    info = None
    rois = 0
    with open(sys.argv[2], "wb") as f:
        w = Writer(f)
        schema = w.register_msgdef("kpe_msgs/msg/RoiEncodingArray", SCHEMA)
        for m in read_ros2_messages(sys.argv[1]):
            if m.channel.topic == "/camera/camera_info":
                info = m.ros_msg
            elif m.channel.topic == "/detections" and info is not None:
                k = info.k
                d = m.ros_msg.detections
                c = np.array([[x.bbox.center.position.x, x.bbox.center.position.y, x.bbox.size_x, x.bbox.size_y] for x in d])
                boxes = np.stack([c[:, 0] - c[:, 2] / 2, c[:, 1] - c[:, 3] / 2, c[:, 0] + c[:, 2] / 2, c[:, 1] + c[:, 3] / 2], axis=1)
                clipped = np.clip(boxes, 0, [info.width - 1, info.height - 1] * 2)
                keep = (clipped[:, 2] > clipped[:, 0]) & (clipped[:, 3] > clipped[:, 1])
                ang, sp = sparse_kpe(clipped[keep], k[0], k[4], k[2], k[5])
                out = {"header": m.ros_msg.header, "image_width": info.width, "image_height": info.height,
                       "fx": k[0], "fy": k[4], "cx": k[2], "cy": k[5], "distortion_model": "", "encoding": "kpe",
                       "dense_layout": "chw", "num_frequencies": L, "rois": [
                           {"id": d[i].id, "x_min": float(b[0]), "y_min": float(b[1]), "x_max": float(b[2]), "y_max": float(b[3]),
                            "clipped": bool((b != boxes[i]).any()), "angles": a.tolist(), "sparse": s.tolist(), "dense_channels": 0,
                            "dense_height": 0, "dense_width": 0, "dense": [], "crop": EMPTY_IMAGE}
                           for i, b, a, s in zip(np.flatnonzero(keep), clipped[keep], ang, sp)]}
                rois += int(keep.sum())
                w.write_message("/kpe/encodings", schema, out, log_time=m.log_time_ns, publish_time=m.log_time_ns)
        w.finish()
    print(json.dumps({"seconds": time.perf_counter() - start, "rois": rois}))


if __name__ == "__main__":
    main()
