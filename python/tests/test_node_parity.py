"""Bit for bit with the node: a log written here (mcap-ros2-support's writer) is replayed by
`kpe_node replay` with crops and dense on; the same camera infos, boxes and images then go
to the package, and every float and byte of every ROI must be identical. Pinhole,
plumb_bob (with binning and roi), rational_polynomial and equidistant cameras; mono8, mono16,
rgb8, bgr8 and rgba8 images; every region policy and interpolation."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import kpe_node

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tests" / "peers"))
from mcap_ros2.reader import read_ros2_messages  # noqa: E402
from mcap_ros2.writer import Writer  # noqa: E402
from ros_defs import CAMERA_INFO, DETECTION_2D_ARRAY, IMAGE  # noqa: E402

IDENTITY = [1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0]
# (published size after roi and binning is what the images have)
CAMERAS = [
    dict(width=320, height=240, distortion_model="", d=[], k=[260.0, 0, 161.0, 0, 262.0, 118.0, 0, 0, 1]),
    dict(width=800, height=600, distortion_model="plumb_bob", d=[-0.28, 0.07, 0.0002, 2e-5, 0.0],
         k=[560.0, 0, 400.0, 0, 565.0, 300.0, 0, 0, 1], binning_x=2, binning_y=2,
         roi=dict(x_offset=80, y_offset=60, width=640, height=480, do_rectify=False)),
    dict(width=320, height=200, distortion_model="rational_polynomial",
         d=[0.3, -0.05, 3e-4, -1e-4, -0.002, 0.6, 0.01, -0.01], k=[175.0, 0, 159.0, 0, 174.7, 101.0, 0, 0, 1]),
    dict(width=320, height=256, distortion_model="equidistant", d=[0.05, -0.01, 0.002, -0.0003],
         k=[82.5, 0, 160.5, 0, 82.75, 127.5, 0, 0, 1]),
]
FORMATS = {"mono8": (1, np.uint8), "mono16": (1, np.uint16), "rgb8": (3, np.uint8), "bgr8": (3, np.uint8), "rgba8": (4, np.uint8)}
FRAMES_PER_FORMAT = 52  # 13 per camera
BOXES_PER_FRAME = 10
POLICIES = [
    {"crops.interpolation": "bilinear", "roi.outside": "clip", "roi.aspect": "stretch"},
    {"crops.interpolation": "bicubic", "roi.outside": "keep", "roi.aspect": "square", "roi.scale": 1.5},
    {"crops.interpolation": "area", "roi.outside": "paper", "roi.aspect": "grid", "crops.pad_value": 77},
]
COMMON = {"mode": "both", "crops.enabled": True, "crops.height": 12, "crops.width": 10, "num_frequencies": 3}


def published(cam):
    roi = cam.get("roi", {})
    w = (roi.get("width") or cam["width"]) // (cam.get("binning_x") or 1)
    h = (roi.get("height") or cam["height"]) // (cam.get("binning_y") or 1)
    return w, h


def info_msg(cam, stamp):
    k = cam["k"]
    return {
        "header": {"stamp": stamp, "frame_id": "cam"}, "height": cam["height"], "width": cam["width"],
        "distortion_model": cam["distortion_model"], "d": cam["d"], "k": k, "r": IDENTITY,
        "p": [k[0], 0.0, k[2], 0.0, 0.0, k[4], k[5], 0.0, 0.0, 0.0, 1.0, 0.0],
        "binning_x": cam.get("binning_x", 0), "binning_y": cam.get("binning_y", 0),
        "roi": cam.get("roi", {"x_offset": 0, "y_offset": 0, "width": 0, "height": 0, "do_rectify": False}),
    }


def pixels(rng, w, h, fmt):
    ch, dtype = FORMATS[fmt]
    top = 65535 if dtype == np.uint16 else 255
    yy, xx = np.mgrid[0:h, 0:w]
    base = (xx * 7 + yy * 3)[..., None] + np.arange(ch) * 40
    a = (base + rng.integers(0, 60, (h, w, ch))) % (top + 1)
    a = a.astype(dtype)
    return a[..., 0] if ch == 1 else a


def write_log(path, rng):
    frames = []
    with open(path, "wb") as f:
        w = Writer(f)
        s_info = w.register_msgdef("sensor_msgs/msg/CameraInfo", CAMERA_INFO)
        s_det = w.register_msgdef("vision_msgs/msg/Detection2DArray", DETECTION_2D_ARRAY)
        s_img = w.register_msgdef("sensor_msgs/msg/Image", IMAGE)
        t = 1_700_000_000 * 10**9
        n = 0
        for fmt in FORMATS:
            for i in range(FRAMES_PER_FORMAT):
                cam = CAMERAS[i % len(CAMERAS)]
                pw, ph = published(cam)
                stamp = {"sec": t // 10**9, "nanosec": t % 10**9}
                img = pixels(rng, pw, ph, fmt)
                ch = FORMATS[fmt][0]
                bpp = img.dtype.itemsize * ch
                boxes = []
                for _ in range(BOXES_PER_FRAME):
                    bw, bh = rng.uniform(2, pw * 0.6), rng.uniform(2, ph * 0.6)
                    cx, cy = rng.uniform(-0.1 * pw, 1.1 * pw), rng.uniform(-0.1 * ph, 1.1 * ph)
                    boxes.append([cx, cy, bw, bh])
                dets = [{"header": {"stamp": stamp, "frame_id": "cam"}, "results": [],
                         "bbox": {"center": {"position": {"x": b[0], "y": b[1]}, "theta": 0.0}, "size_x": b[2], "size_y": b[3]},
                         "id": str(j)} for j, b in enumerate(boxes)]
                w.write_message("/camera/camera_info", s_info, info_msg(cam, stamp), log_time=t, publish_time=t, sequence=n)
                w.write_message("/camera/image_raw", s_img, {
                    "header": {"stamp": stamp, "frame_id": "cam"}, "height": ph, "width": pw, "encoding": fmt,
                    "is_bigendian": 0, "step": pw * bpp, "data": img.tobytes()}, log_time=t + 1, publish_time=t + 1, sequence=n)
                w.write_message("/detections", s_det, {"header": {"stamp": stamp, "frame_id": "cam"}, "detections": dets},
                                log_time=t + 2, publish_time=t + 2, sequence=n)
                frames.append(((stamp["sec"], stamp["nanosec"]), cam, fmt, img, np.array(boxes)))
                t += 50_000_000
                n += 1
        w.finish()
    return frames


def bits(a):
    return np.asarray(a, dtype=np.float32).view(np.uint32)


@pytest.fixture(scope="module")
def log(tmp_path_factory):
    path = tmp_path_factory.mktemp("parity") / "in.mcap"
    return path, write_log(path, np.random.default_rng(20261221))


@pytest.mark.parametrize("policy", range(len(POLICIES)))
def test_every_value_and_byte_equals_the_node_s(log, kpe_bin, tmp_path, policy):
    path, frames = log
    params = {**COMMON, **POLICIES[policy]}
    out = tmp_path / "out.mcap"
    args = [kpe_bin, "replay", str(path), "--out", str(out), "--no-passthrough", "--ros-args"]
    for k, v in params.items():
        args += ["-p", f"{k}:={str(v).lower() if isinstance(v, bool) else v}"]
    subprocess.run(args, check=True, capture_output=True)
    node = {(m.ros_msg.header.stamp.sec, m.ros_msg.header.stamp.nanosec): m.ros_msg
            for m in read_ros2_messages(str(out), topics=["/kpe/encodings"])}
    assert len(node) == len(frames)
    enc = kpe_node.Encoder(params)
    rois = images = 0
    per_format = {f: 0 for f in FORMATS}
    for key, cam, fmt, img, boxes in frames:
        msg = node[key]
        got = enc.crops(kpe_node.Camera.from_camera_info(cam), img, boxes, box_format="cxcywh", encoding=fmt)
        assert len(msg.rois) == len(got["index"]), key
        for j, roi in enumerate(msg.rois):
            assert [roi.x_min, roi.y_min, roi.x_max, roi.y_max] == got["regions"][j].tolist()
            assert roi.clipped == bool(got["clipped"][j])
            assert np.array_equal(bits(roi.angles), bits(got["angles"][j]))
            assert np.array_equal(bits(roi.sparse), bits(got["sparse"][j]))
            assert np.array_equal(bits(roi.dense), bits(got["dense"][j].ravel()))
            assert bytes(roi.crop.data) == got["crops"][j].tobytes(), (key, j, fmt)
            assert (roi.crop.height, roi.crop.width) == got["crops"][j].shape[:2]
        rois += len(msg.rois)
        images += 1
        per_format[fmt] += 1
    assert rois >= 2000 and min(per_format.values()) >= 50, (rois, per_format)
    print(f"policy {policy}: {images} frames, {rois} ROIs identical to kpe_node replay")
