"""The region and crop recipes checked against OpenCV itself (opencv-python-headless).

    crops_opencv.py make IN.mcap RECIPE [jpeg|png]  random images (rgb8, bgr8, mono8) and
                                                    boxes; with a codec, the images go as
                                                    compressed_image_transport sends them
    crops_opencv.py check IN.mcap OUT.mcap RECIPE [TENSORS.npz]

A compressed image is decoded here by OpenCV (`imdecode`, libjpeg-turbo / libpng), then
cropped by OpenCV as a raw one is.

RECIPE is one of the settings the test runs kpe_node with (see RECIPES). For every ROI
the region is rebuilt here from the detection (an f64 model of SPEC section 3, "The region"),
the crop is made by OpenCV (`warpAffine` with WARP_INVERSE_MAP at the dense grid's points,
INTER_CUBIC / INTER_LINEAR with BORDER_CONSTANT or BORDER_REPLICATE; `resize` with
INTER_AREA over a pixel-aligned region) and the sparse KPE is evaluated in f64. With
TENSORS (what the shared-memory consumer saved), each tensor is checked against numpy
normalisation of the message's crop and of OpenCV's.

The paper's published code crops a square of 1.5 x the box's longer side, pads with zeros,
uses INTER_CUBIC and encodes the square clipped to the image (`paper` here). It rounds
the box to integers and maps the crop's pixel j to x0 + j * s / W; kpe_node keeps float
pixel coordinates and samples at pixel centres, x0 + (j + 0.5) * s / W, so the test
gives OpenCV those points.
"""

import math
import sys

import cv2
import numpy as np
from mcap_ros2.reader import read_ros2_messages
from mcap_ros2.writer import Writer

from ros_defs import CAMERA_INFO, COMPRESSED_IMAGE, DETECTION_2D_ARRAY, IMAGE, sinusoids

IDENTITY = [1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0]
GRID = 32  # crop and dense grid (W = H); the test's parameters say the same
L = 4
MEAN, STD = np.array([0.485, 0.456, 0.406]), np.array([0.229, 0.224, 0.225])

# recipe -> (aspect, scale, outside, interpolation)
RECIPES = {
    "paper": ("square", 1.5, "paper", "bicubic"),
    "bicubic_keep": ("grid", 1.2, "keep", "bicubic"),
    "bicubic_clip": ("stretch", 1.0, "clip", "bicubic"),
    "bilinear_keep": ("square", 1.3, "keep", "bilinear"),
    "area": ("stretch", 1.0, "clip", "area"),
}
ENCODINGS = ["rgb8", "bgr8", "mono8"]


def camera(w, h):
    fx, fy, cx, cy = 0.9 * w, 0.88 * w, w / 2 - 3.5, h / 2 + 2.25
    return {"header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": "cam"},
            "height": h, "width": w, "distortion_model": "plumb_bob", "d": [0.0] * 5,
            "k": [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0], "r": IDENTITY,
            "p": [fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0],
            "binning_x": 0, "binning_y": 0,
            "roi": {"x_offset": 0, "y_offset": 0, "width": 0, "height": 0, "do_rectify": False}}


def picture(rng, w, h, ch, smooth):
    """Noise, or smooth noise (a coarse grid resized up): OpenCV's warpAffine rounds sample
    points to 1/32 pixel, which moves a value by at most the slope / 64 (under a grey level
    on smooth images); on raw noise the boxes are chosen so that every point is on that grid."""
    if smooth:
        coarse = rng.integers(0, 256, (h // 16 + 2, w // 16 + 2, ch)).astype(np.float32)
        img = cv2.resize(coarse, (w, h), interpolation=cv2.INTER_LINEAR)
        img = np.clip(np.rint(img.reshape(h, w, ch)), 0, 255).astype(np.uint8)
    else:
        img = rng.integers(0, 256, (h, w, ch), dtype=np.uint8)
    return img


def lattice_box(rng, w, h, scale):
    """A box whose square region (side s = scale x the longer side, a whole number of pixels
    for GRID 32) puts every crop sample on OpenCV's 1/32 lattice, centred anywhere, also past
    the edges."""
    s = float(rng.integers(8, 40))
    side = s / scale                       # the box's longer side
    sx, sy = (side, side * rng.uniform(0.4, 1.0)) if rng.random() < 0.5 else (side * rng.uniform(0.4, 1.0), side)
    # x0 + 0.5 s / GRID on the lattice: x0 = k / 32 - s / 64.
    def centre(lim):
        k = int(rng.integers(-8 * 32, (lim + 8) * 32))
        return k / 32 - s / 64 + s / 2
    return centre(w), centre(h), sx, sy


def random_box(rng, w, h):
    sx, sy = rng.uniform(6, w * 0.6), rng.uniform(6, h * 0.6)
    return rng.uniform(-0.2 * w, 1.2 * w), rng.uniform(-0.2 * h, 1.2 * h), sx, sy


def area_box(rng, w, h):
    """Pixel-aligned (edges at k - 0.5), inside the image, larger than the grid on both axes."""
    bw, bh = int(rng.integers(GRID + 3, w - 2)), int(rng.integers(GRID + 3, h - 2))
    x0, y0 = int(rng.integers(1, w - bw)), int(rng.integers(1, h - bh))
    return x0 - 0.5 + bw / 2, y0 - 0.5 + bh / 2, float(bw), float(bh)


def det(i, cx, cy, sx, sy):
    return {"header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": "cam"}, "results": [],
            "bbox": {"center": {"position": {"x": cx, "y": cy}, "theta": 0.0}, "size_x": sx, "size_y": sy},
            "id": str(i)}


def compressed(im, img, codec, i):
    """`im` as compressed_image_transport sends it: colour encoded from BGR, the format
    naming the original encoding; every third frame names only the codec (cv_bridge)."""
    enc = im["encoding"]
    bgr = img[..., ::-1] if enc == "rgb8" else img
    args = [cv2.IMWRITE_JPEG_QUALITY, [60, 85, 95][i % 3]] if codec == "jpeg" else []
    ok, data = cv2.imencode("." + ("jpg" if codec == "jpeg" else "png"), np.ascontiguousarray(bgr), args)
    assert ok
    wire = "mono8" if enc == "mono8" else "bgr8"
    fmt = codec if i % 3 == 0 and enc != "rgb8" else f"{enc}; {codec} compressed {wire}"
    return {"header": im["header"], "format": fmt, "data": data.tobytes()}


def make(path, recipe, codec=None):
    """Noise images with lattice boxes where the recipe's region is a square kept whole;
    smooth images with random boxes otherwise (a clipped region leaves the lattice)."""
    _, scale, outside, _ = RECIPES[recipe]
    rng = np.random.default_rng(20241216)
    with open(path, "wb") as f:
        w = Writer(f)
        s_info = w.register_msgdef("sensor_msgs/msg/CameraInfo", CAMERA_INFO)
        s_img = w.register_msgdef("sensor_msgs/msg/Image", IMAGE)
        s_cmp = w.register_msgdef("sensor_msgs/msg/CompressedImage", COMPRESSED_IMAGE)
        s_det = w.register_msgdef("vision_msgs/msg/Detection2DArray", DETECTION_2D_ARRAY)
        for i in range(12):
            enc = ENCODINGS[i % 3]
            ch = 1 if enc == "mono8" else 3
            iw, ih = [(160, 120), (211, 97), (128, 160)][i // 3 % 3]
            smooth = i % 2 == 1 or outside == "clip"
            stamp = {"sec": 100 + i, "nanosec": 0}
            t = (100 + i) * 1_000_000_000
            info = camera(iw, ih)
            info["header"]["stamp"] = stamp
            img = picture(rng, iw, ih, ch, smooth)
            im = {"header": {"stamp": stamp, "frame_id": "cam"}, "height": ih, "width": iw, "encoding": enc,
                  "is_bigendian": 0, "step": iw * ch, "data": img.tobytes()}
            boxes = [random_box(rng, iw, ih) if smooth else lattice_box(rng, iw, ih, scale) for _ in range(10)]
            boxes += [area_box(rng, iw, ih) for _ in range(4)]
            d = {"header": {"stamp": stamp, "frame_id": "cam"}, "detections": [det(k, *b) for k, b in enumerate(boxes)]}
            w.write_message("/camera/camera_info", s_info, info, log_time=t, publish_time=t, sequence=i)
            if codec:
                w.write_message("/camera/image_raw/compressed", s_cmp, compressed(im, img, codec, i),
                                log_time=t, publish_time=t, sequence=i)
            else:
                w.write_message("/camera/image_raw", s_img, im, log_time=t, publish_time=t, sequence=i)
            w.write_message("/detections", s_det, d, log_time=t + 1000, publish_time=t + 1000, sequence=i)
        w.finish()


def region(b, w, h, recipe):
    """(crop region, encoded region, beyond_image) or None (dropped), in f64 (SPEC section 3)."""
    aspect, scale, outside, _ = RECIPES[recipe]
    cx, cy, sx, sy = b
    if aspect == "square":
        sx = sy = max(sx, sy)
    elif aspect == "grid":  # GRID x GRID: square
        sx = sy = max(sx, sy)
    sx, sy = sx * scale, sy * scale
    full = (cx - sx / 2, cy - sy / 2, cx + sx / 2, cy + sy / 2)
    clip = (max(full[0], 0.0), max(full[1], 0.0), min(full[2], w - 1.0), min(full[3], h - 1.0))
    if not (clip[2] > clip[0] and clip[3] > clip[1]):
        return None
    beyond = clip != full
    if outside == "clip":
        return clip, clip, False
    if outside == "keep":
        return full, full, beyond
    return full, clip, beyond


def opencv_crop(img, reg, recipe):
    _, _, outside, interp = RECIPES[recipe]
    x0, y0, x1, y1 = reg
    fx, fy = (x1 - x0) / GRID, (y1 - y0) / GRID
    if interp == "area":
        # Pixel-aligned: the region's edges are k - 0.5, so INTER_AREA over those pixels.
        a, b = int(round(x0 + 0.5)), int(round(x1 - 0.5))
        c, d = int(round(y0 + 0.5)), int(round(y1 - 0.5))
        out = cv2.resize(img[c:d + 1, a:b + 1], (GRID, GRID), interpolation=cv2.INTER_AREA)
    else:
        m = np.array([[fx, 0.0, x0 + 0.5 * fx], [0.0, fy, y0 + 0.5 * fy]])
        flag = cv2.INTER_CUBIC if interp == "bicubic" else cv2.INTER_LINEAR
        border = cv2.BORDER_REPLICATE if outside == "clip" else cv2.BORDER_CONSTANT
        out = cv2.warpAffine(img, m, (GRID, GRID), flags=flag | cv2.WARP_INVERSE_MAP,
                             borderMode=border, borderValue=(0, 0, 0, 0))
    return out.reshape(GRID, GRID, -1)


def sparse_kpe(reg, info):
    fx, cx, fy, cy = info.k[0], info.k[2], info.k[4], info.k[5]
    x0, y0, x1, y1 = reg
    pts = [((x0 + x1) / 2, (y0 + y1) / 2), (x0, y0), (x0, y1), (x1, y0), (x1, y1)]
    ang = [a for u, v in pts for a in (math.atan((u - cx) / fx), math.atan((v - cy) / fy))]
    return ang, sinusoids(ang[:2], L) + sinusoids(ang[2:], L)


def normalised(crop, enc):
    rgb = crop[..., ::-1] if enc == "bgr8" else crop
    x = rgb.astype(np.float64) / 255.0
    if enc == "mono8":
        return ((x - MEAN[0]) / STD[0]).transpose(2, 0, 1)
    return ((x - MEAN) / STD).transpose(2, 0, 1)


def read(path):
    out = {}
    for m in read_ros2_messages(path):
        if m.channel.topic == "/kpe/annotations":
            continue  # no header; tests/annotations.rs checks it
        key = (m.ros_msg.header.stamp.sec, m.ros_msg.header.stamp.nanosec)
        out.setdefault(key, {})[m.channel.topic] = m.ros_msg
    return out


def frame_image(msgs):
    """(pixels H x W x C, encoding) of a frame's image, raw or decoded by OpenCV."""
    if "/camera/image_raw" in msgs:
        im = msgs["/camera/image_raw"]
        ch = 1 if im.encoding == "mono8" else 3
        return np.frombuffer(bytes(im.data), np.uint8).reshape(im.height, im.width, ch), im.encoding
    c = msgs["/camera/image_raw/compressed"]
    img = cv2.imdecode(np.frombuffer(bytes(c.data), np.uint8), cv2.IMREAD_UNCHANGED)
    named = c.format.split(";")[0].strip() if ";" in c.format else ("mono8" if img.ndim == 2 else "bgr8")
    if named == "rgb8":
        img = img[..., ::-1]
    return img.reshape(img.shape[0], img.shape[1], -1), named


def check(inp, outp, recipe, tensors_path=None):
    area = RECIPES[recipe][3] == "area"
    frames_in, frames_out = read(inp), read(outp)
    tensors = dict(np.load(tensors_path)) if tensors_path else {}
    stats = {"rois": 0, "crop_max": 0, "enc_err": 0.0, "tensor_err": 0.0, "tensor_cv_err": 0.0,
             "beyond": 0, "differ": 0, "tensors": 0}
    for key, msgs in sorted(frames_in.items()):
        info, dets = msgs["/camera/camera_info"], msgs["/detections"]
        enc = frames_out[key]["/kpe/encodings"]
        img, encoding = frame_image(msgs)
        ih, iw, ch = img.shape
        want = []
        for d in dets.detections:
            is_area = int(d.id) >= 10
            if is_area != area:
                continue
            b = (d.bbox.center.position.x, d.bbox.center.position.y, d.bbox.size_x, d.bbox.size_y)
            r = region(b, iw, ih, recipe)
            if r is not None:
                want.append((d.id, r))
        got = [r for r in enc.rois if (int(r.id) >= 10) == area]
        assert [g.id for g in got] == [i for i, _ in want], (key, [g.id for g in got], [i for i, _ in want])
        t = tensors.get(f"{key[0]}_{key[1]}")
        for (rid, (crop_reg, enc_reg, beyond)), r in zip(want, got):
            have = (r.x_min, r.y_min, r.x_max, r.y_max)
            assert max(abs(a - b) for a, b in zip(have, enc_reg)) < 1e-9, (key, rid, have, enc_reg)
            ang, sp = sparse_kpe(enc_reg, info)
            err = max(max(abs(a - b) for a, b in zip(r.angles, ang)), max(abs(a - b) for a, b in zip(r.sparse, sp)))
            assert err <= 2e-6, (key, rid, err)
            stats["enc_err"] = max(stats["enc_err"], err)
            ours = np.frombuffer(bytes(r.crop.data), np.uint8).reshape(GRID, GRID, ch)
            cv = opencv_crop(img, crop_reg, recipe)
            diff = np.abs(ours.astype(int) - cv.astype(int))
            assert diff.max() <= 1, (key, rid, recipe, int(diff.max()), crop_reg)
            stats["crop_max"] = max(stats["crop_max"], int(diff.max()))
            stats["differ"] += int((diff > 0).sum())
            stats["beyond"] += int(beyond)
            stats["rois"] += 1
            if t is not None:
                index = [k for k, x in enumerate(enc.rois) if x.id == rid][0]
                ten = t[index]
                mine = normalised(ours, encoding)
                e = float(np.abs(ten - mine).max())
                assert e <= 1e-5, ("tensor vs message crop", key, rid, e)
                # Against OpenCV's crop: 1e-5 where the crops agree, one grey level where not.
                std = np.array([STD[0]] if ch == 1 else STD).reshape(-1, 1, 1)
                rgb_diff = diff[..., ::-1] if encoding == "bgr8" else diff
                slack = rgb_diff.transpose(2, 0, 1) / (255.0 * std)
                e_cv = float((np.abs(ten - normalised(cv, encoding)) - slack).max())
                assert e_cv <= 1e-5, ("tensor vs OpenCV crop", key, rid, e_cv)
                stats["tensor_err"] = max(stats["tensor_err"], e)
                stats["tensor_cv_err"] = max(stats["tensor_cv_err"], e_cv)
                stats["tensors"] += 1
    assert stats["rois"] >= 30, stats
    if tensors_path:
        assert stats["tensors"] == stats["rois"], stats
    share = stats["differ"] / max(1, stats["rois"] * GRID * GRID)
    print(f"ok {recipe}: {stats['rois']} ROIs ({stats['beyond']} beyond the image), crops within "
          f"{stats['crop_max']} grey level ({share:.3%} of samples off by one), encodings within "
          f"{stats['enc_err']:.1e}, {stats['tensors']} tensors within {stats['tensor_err']:.1e} of the "
          f"message crop and {max(stats['tensor_cv_err'], 0.0):.1e} of OpenCV's", flush=True)


if __name__ == "__main__":
    if sys.argv[1] == "make":
        make(sys.argv[2], sys.argv[3], *sys.argv[4:5])
    else:
        check(sys.argv[2], sys.argv[3], sys.argv[4], sys.argv[5] if len(sys.argv) > 5 else None)
