"""Writes a test log with mcap-ros2-support's writer: camera infos of every lens model (with
binning and roi) and boxes that are normal, clipped, rotated, NaN, zero-size or outside.

usage: make_inputs.py OUT.mcap
"""

import math
import sys

from mcap_ros2.writer import Writer

from ros_defs import CAMERA_INFO, DETECTION_2D_ARRAY

IDENTITY = [1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0]


def info(stamp, w, h, fx, fy, cx, cy, model, d, bx=0, by=0, roi=(0, 0, 0, 0)):
    return {
        "header": {"stamp": stamp, "frame_id": "cam"},
        "height": h, "width": w, "distortion_model": model, "d": d,
        "k": [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0], "r": IDENTITY,
        "p": [fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0],
        "binning_x": bx, "binning_y": by,
        "roi": {"x_offset": roi[0], "y_offset": roi[1], "width": roi[2], "height": roi[3], "do_rectify": False},
    }


CAMERAS = [
    (1242, 375, 721.5377, 721.5377, 609.5593, 172.854, "plumb_bob", [0.0] * 5, 0, 0, (0, 0, 0, 0)),
    (1280, 720, 900.0, 905.0, 640.0, 360.0, "plumb_bob", [-0.28, 0.07, 0.0002, 2e-5, 0.0], 2, 2, (100, 60, 1000, 600)),
    (1920, 1080, 1050.0, 1048.0, 955.0, 545.0, "rational_polynomial", [0.3, -0.05, 3e-4, -1e-4, -0.002, 0.6, 0.01, -0.01], 0, 0, (0, 0, 0, 0)),
    (1280, 1024, 330.0, 331.0, 642.0, 510.0, "equidistant", [0.05, -0.01, 0.002, -0.0003], 0, 0, (0, 0, 0, 0)),
    (640, 480, 518.857, 519.47, 325.582, 253.736, "plumb_bob", [0.2079662, -0.5861383, 0.0007223, 0.001048, 0.4985699], 1, 1, (0, 0, 0, 0)),
    # An uncalibrated camera: K all zero. Its frame must be skipped, not encoded.
    (640, 480, 0.0, 0.0, 0.0, 0.0, "plumb_bob", [0.0] * 5, 0, 0, (0, 0, 0, 0)),
]


def det(i, cx, cy, sx, sy, theta=0.0, ident=None):
    return {
        "header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": "cam"},
        "results": [{"hypothesis": {"class_id": "car", "score": 0.5}, "pose": {
            "pose": {"position": {"x": 0.0, "y": 0.0, "z": 0.0}, "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}},
            "covariance": [0.0] * 36}}],
        "bbox": {"center": {"position": {"x": cx, "y": cy}, "theta": theta}, "size_x": sx, "size_y": sy},
        "id": ident if ident is not None else "",
    }


def boxes(w, h):
    out = [
        det(0, w * 0.5, h * 0.5, w * 0.2, h * 0.3, ident="center"),
        det(1, w * 0.1, h * 0.2, w * 0.1, h * 0.1),
        det(2, w * 0.02, h * 0.95, w * 0.1, h * 0.2, ident="clipped"),
        det(3, w * 0.7, h * 0.4, w * 0.15, h * 0.05, theta=0.4, ident="rotated"),
        det(4, math.nan, h * 0.5, 10.0, 10.0, ident="nan"),
        det(5, w * 0.3, h * 0.3, 0.0, 10.0, ident="zero"),
        det(6, w * 0.3, h * 0.3, -5.0, 10.0, ident="negative"),
        det(7, w * 2.0, h * 2.0, 10.0, 10.0, ident="outside"),
        det(8, w * 0.9, h * 0.8, w * 0.05, h * 0.08, ident="edge"),
    ]
    return out


def main():
    with open(sys.argv[1], "wb") as f:
        writer = Writer(f)
        s_info = writer.register_msgdef("sensor_msgs/msg/CameraInfo", CAMERA_INFO)
        s_det = writer.register_msgdef("vision_msgs/msg/Detection2DArray", DETECTION_2D_ARRAY)
        t = 1_700_000_000 * 10**9
        for i, cam in enumerate(CAMERAS * 2):
            stamp = {"sec": (t // 10**9), "nanosec": t % 10**9}
            w, h, fx, fy, cx, cy, model, d, bx, by, roi = cam
            writer.write_message("/camera/camera_info", s_info, info(stamp, w, h, fx, fy, cx, cy, model, d, bx, by, roi), log_time=t, publish_time=t, sequence=i)
            pw = (roi[2] or w) // (bx or 1)
            ph = (roi[3] or h) // (by or 1)
            msg = {"header": {"stamp": stamp, "frame_id": "cam"}, "detections": boxes(pw, ph)}
            writer.write_message("/detections", s_det, msg, log_time=t + 20_000_000, publish_time=t + 20_000_000, sequence=i)
            t += 100_000_000
        writer.finish()


if __name__ == "__main__":
    main()
