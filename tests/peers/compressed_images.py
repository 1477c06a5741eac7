"""Compressed camera images for the tests, written by OpenCV and Pillow, and the pixels
OpenCV decodes them to (cv2.imdecode, IMREAD_UNCHANGED: libjpeg-turbo and libpng).

    compressed_images.py files DIR          JPEG and PNG files, DIR/manifest.json, and each
                                            file's OpenCV pixels as DIR/<name>.raw
    compressed_images.py bag DIR            a rosbag2 folder (MCAP storage, written by
                                            rosbags) with /camera/image_raw/compressed,
                                            camera info and detections; crops_opencv.py
                                            checks the replay against it

The files cover what robots record: compressed_image_transport's JPEG (OpenCV, qualities
50-95, 4:4:4 / 4:2:2 / 4:2:0, grey), Pillow's (its subsamplings, progressive), odd sizes
(1917 x 1079), and PNG of 8 and 16 bits in grey, RGB, RGBA, grey + alpha and palette.
"""

import io
import json
import os
import sys

import cv2
import numpy as np
from PIL import Image as PilImage

SAMPLING = {
    "444": cv2.IMWRITE_JPEG_SAMPLING_FACTOR_444,
    "422": cv2.IMWRITE_JPEG_SAMPLING_FACTOR_422,
    "420": cv2.IMWRITE_JPEG_SAMPLING_FACTOR_420,
}


def scene(rng, w, h):
    """Smooth gradients, solid shapes with hard edges and sensor-like noise (BGR)."""
    y, x = np.mgrid[0:h, 0:w]
    img = np.stack([x * 255 // max(w, 1), y * 255 // max(h, 1), (x + 2 * y) % 256], -1).astype(np.int16)
    img += rng.integers(-12, 13, img.shape, dtype=np.int16)
    img = img.clip(0, 255).astype(np.uint8)
    for _ in range(max(4, w * h // 40000)):
        c = tuple(int(v) for v in rng.integers(0, 256, 3))
        p = (int(rng.integers(0, w)), int(rng.integers(0, h)))
        if rng.random() < 0.5:
            cv2.circle(img, p, int(rng.integers(3, max(4, min(w, h) // 4))), c, -1)
        else:
            q = (int(rng.integers(0, w)), int(rng.integers(0, h)))
            cv2.rectangle(img, p, q, c, -1)
    return img


def cv_jpeg(img, quality, sampling):
    ok, buf = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, quality,
                                         cv2.IMWRITE_JPEG_SAMPLING_FACTOR, SAMPLING[sampling]])
    assert ok
    return buf.tobytes()


def pil_bytes(arr, mode, fmt, **kw):
    """`arr` saved by Pillow; `mode` LA is built from two planes, others follow the array."""
    out = io.BytesIO()
    if mode == "LA":
        im = PilImage.merge("LA", [PilImage.fromarray(arr[..., 0].copy()), PilImage.fromarray(arr[..., 1].copy())])
    else:
        im = PilImage.fromarray(arr)
    im.save(out, format=fmt, **kw)
    return out.getvalue()


def jpeg_cases(rng):
    """(name, bytes) of every JPEG; the first is the size the issue names."""
    big = scene(rng, 1917, 1079)
    yield "cv_q90_420_1917x1079", cv_jpeg(big, 90, "420")
    for q in (50, 75, 95):
        for s in ("444", "422", "420"):
            w, h = [(641, 359), (333, 211), (128, 97)][(q // 25 + len(s)) % 3]
            yield f"cv_q{q}_{s}_{w}x{h}", cv_jpeg(scene(rng, w, h), q, s)
    grey = cv2.cvtColor(scene(rng, 517, 301), cv2.COLOR_BGR2GRAY)
    yield "cv_q80_grey_517x301", cv_jpeg(grey, 80, "444")
    rgb = scene(rng, 719, 405)[..., ::-1].copy()
    for q, sub in ((60, 0), (85, 1), (92, 2)):
        yield f"pil_q{q}_sub{sub}_719x405", pil_bytes(rgb, "RGB", "JPEG", quality=q, subsampling=sub)
    yield "pil_q88_progressive_719x405", pil_bytes(rgb, "RGB", "JPEG", quality=88, progressive=True)
    yield "pil_q70_grey_255x99", pil_bytes(grey[:99, :255].copy(), "L", "JPEG", quality=70)


def png_cases(rng):
    """(name, bytes) of every PNG kpe_node decodes."""
    img = scene(rng, 333, 187)
    yield "cv_bgr8", cv2.imencode(".png", img)[1].tobytes()
    bgra = np.dstack([img, rng.integers(0, 256, img.shape[:2], dtype=np.uint8)])
    yield "cv_bgra8", cv2.imencode(".png", bgra)[1].tobytes()
    grey = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
    yield "cv_mono8", cv2.imencode(".png", grey)[1].tobytes()
    deep = (grey.astype(np.uint16) * 257 + rng.integers(0, 257, grey.shape)).astype(np.uint16)
    yield "cv_mono16", cv2.imencode(".png", deep)[1].tobytes()
    rgb = img[..., ::-1].copy()
    yield "pil_rgb", pil_bytes(rgb, "RGB", "PNG")
    yield "pil_rgba", pil_bytes(bgra[..., [2, 1, 0, 3]].copy(), "RGBA", "PNG")
    yield "pil_grey", pil_bytes(grey, "L", "PNG")
    yield "pil_grey16", pil_bytes(deep, None, "PNG")
    yield "pil_grey_alpha", pil_bytes(np.dstack([grey, grey[::-1]]).copy(), "LA", "PNG")
    out = io.BytesIO()
    PilImage.fromarray(rgb).quantize(colors=37).save(out, format="PNG")
    yield "pil_palette", out.getvalue()


def files(d):
    rng = np.random.default_rng(20261221)
    manifest = []
    for codec, cases in (("jpeg", jpeg_cases(rng)), ("png", png_cases(rng))):
        for name, data in cases:
            path = os.path.join(d, f"{name}.{codec}")
            with open(path, "wb") as f:
                f.write(data)
            ref = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED)
            ch = 1 if ref.ndim == 2 else ref.shape[2]
            ref.astype(ref.dtype.newbyteorder("<")).tofile(os.path.join(d, f"{name}.raw"))
            manifest.append({"file": f"{name}.{codec}", "raw": f"{name}.raw", "codec": codec,
                             "width": ref.shape[1], "height": ref.shape[0], "channels": ch,
                             "bits": 8 * ref.dtype.itemsize})
    with open(os.path.join(d, "manifest.json"), "w") as f:
        json.dump(manifest, f, indent=1)
    print(f"wrote {len(manifest)} files")


def bag(d):
    """A rosbag2 folder of 12 frames: JPEG and PNG (as compressed_image_transport names them)."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    from cdr_peer import sections
    from crops_opencv import camera, det, random_box
    from ros_defs import DETECTION_2D_ARRAY

    ts = get_typestore(Stores.ROS2_HUMBLE)
    # rosbags has no vision_msgs: registered from the definition text the tests write.
    ts.register({k: v for full, text in sections("vision_msgs/msg/Detection2DArray", DETECTION_2D_ARRAY)
                 if full.startswith("vision_msgs/") for k, v in get_types_from_msg(text, full).items()})
    T = ts.types
    rng = np.random.default_rng(7)
    with Writer(d, version=8, storage_plugin=StoragePlugin.MCAP) as w:
        c_info = w.add_connection("/camera/camera_info", "sensor_msgs/msg/CameraInfo", typestore=ts)
        c_img = w.add_connection("/camera/image_raw/compressed", "sensor_msgs/msg/CompressedImage", typestore=ts)
        c_det = w.add_connection("/detections", "vision_msgs/msg/Detection2DArray", typestore=ts)
        for i in range(12):
            iw, ih = [(321, 241), (211, 97)][i % 2]
            t = (100 + i) * 1_000_000_000
            stamp = T["builtin_interfaces/msg/Time"](sec=100 + i, nanosec=0)
            header = T["std_msgs/msg/Header"](stamp=stamp, frame_id="cam")
            info = camera(iw, ih)
            ci = T["sensor_msgs/msg/CameraInfo"](
                header=header, height=ih, width=iw, distortion_model=info["distortion_model"],
                d=np.array(info["d"]), k=np.array(info["k"]), r=np.array(info["r"]), p=np.array(info["p"]),
                binning_x=0, binning_y=0,
                roi=T["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0, width=0, do_rectify=False))
            img = cv2.GaussianBlur(scene(rng, iw, ih), (5, 5), 0)
            if i % 3 == 2:
                fmt, data = "bgr8; png compressed bgr8", cv2.imencode(".png", img)[1]
            elif i % 3 == 1:
                fmt, data = "rgb8; jpeg compressed bgr8", np.frombuffer(cv_jpeg(img, 85, "420"), np.uint8)
            else:
                fmt, data = "jpeg", np.frombuffer(cv_jpeg(img, 92, "422"), np.uint8)
            ci_img = T["sensor_msgs/msg/CompressedImage"](header=header, format=fmt, data=np.asarray(data, np.uint8))
            dets = []
            for k in range(10):
                cx, cy, sx, sy = random_box(rng, iw, ih)
                dets.append(det(k, cx, cy, sx, sy))
            d_msg = T["vision_msgs/msg/Detection2DArray"](header=header, detections=[
                T["vision_msgs/msg/Detection2D"](
                    header=header, results=[], id=x["id"],
                    bbox=T["vision_msgs/msg/BoundingBox2D"](
                        center=T["vision_msgs/msg/Pose2D"](
                            position=T["vision_msgs/msg/Point2D"](x=x["bbox"]["center"]["position"]["x"],
                                                                  y=x["bbox"]["center"]["position"]["y"]),
                            theta=0.0),
                        size_x=x["bbox"]["size_x"], size_y=x["bbox"]["size_y"]))
                for x in dets])
            w.write(c_info, t, ts.serialize_cdr(ci, "sensor_msgs/msg/CameraInfo"))
            w.write(c_img, t, ts.serialize_cdr(ci_img, "sensor_msgs/msg/CompressedImage"))
            w.write(c_det, t + 1000, ts.serialize_cdr(d_msg, "vision_msgs/msg/Detection2DArray"))
    print("wrote the bag")


if __name__ == "__main__":
    {"files": files, "bag": bag}[sys.argv[1]](*sys.argv[2:])
