"""The Python package against what training code uses today, in one process (these machines
are shared, so only the ratios mean much):

- per batch of 64 boxes, `Encoder.encode` against the paper's numpy code (angles with
  np.arctan2 of the centre and corners and their sinusoids, box by box as its dataloaders'
  __getitem__ does), on a pinhole camera (the paper's formula, `lens: pinhole`);
- bicubic 224 x 224 crops of those boxes, `Encoder.crops` against OpenCV's
  `warpAffine(..., INTER_CUBIC)` per crop, with cv2.setNumThreads(1);
- a compressed camera frame: a 1920 x 1080 JPEG (quality 90, 4:2:0) decoded and 32 boxes
  cropped bicubic to 224 x 224, `decode_image` + `Encoder.crops` against `cv2.imdecode` +
  `warpAffine` (the node's path for `image_transport: compressed`).

usage: taskset -c 0 python benches/python_package.py [--json]   (one core, as the goal says)
"""

import json
import sys
import time

import cv2
import numpy as np

import kpe_node

L = 4
W, H = 1242, 375
FX, FY, CX, CY = 721.5377, 721.5377, 609.5593, 172.854


def boxes64(rng):
    x0 = rng.uniform(0, W - 200, 64)
    y0 = rng.uniform(0, H - 150, 64)
    return np.stack([x0, y0, x0 + rng.uniform(20, 200, 64), y0 + rng.uniform(20, 150, 64)], axis=1)


def paper_numpy(boxes):
    """Box by box, as the paper's loaders do it inline."""
    out = []
    freqs = 2.0 ** np.arange(L)
    for x0, y0, x1, y1 in boxes:
        xs = np.array([(x0 + x1) / 2, x0, x0, x1, x1])
        ys = np.array([(y0 + y1) / 2, y0, y1, y0, y1])
        tx = np.arctan2(xs - CX, FX)
        ty = np.arctan2(ys - CY, FY)
        ang = np.stack([tx, ty], axis=1)  # (5, 2)
        arg = ang[None, :, :] * freqs[:, None, None]
        out.append(np.stack([np.sin(arg), np.cos(arg)], axis=-1).ravel().astype(np.float32))
    return out


def opencv_crops(image, boxes, size=224):
    crops = []
    for x0, y0, x1, y1 in boxes:
        sx, sy = (x1 - x0) / size, (y1 - y0) / size
        # Crop pixel (j, i) samples the image at x0 + (j + 0.5) sx - 0.5 (cell centres).
        m = np.array([[sx, 0, x0 + 0.5 * sx - 0.5], [0, sy, y0 + 0.5 * sy - 0.5]])
        crops.append(cv2.warpAffine(image, m, (size, size), flags=cv2.INTER_CUBIC | cv2.WARP_INVERSE_MAP,
                                    borderMode=cv2.BORDER_REPLICATE))
    return crops


def best(f, seconds=1.0):
    f()
    times, start = [], time.perf_counter()
    while time.perf_counter() - start < seconds or len(times) < 5:
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return min(times)


def compressed_frame(rng, crops):
    """Decode + 32 bicubic crops of a 1920 x 1080 JPEG, kpe_node against OpenCV."""
    w, h = 1920, 1080
    y, x = np.mgrid[0:h, 0:w]
    img = np.stack([x * 255 // w, y * 255 // h, (x + y) % 256], -1).astype(np.uint8)
    img = cv2.GaussianBlur(img, (5, 5), 0)
    for _ in range(80):
        c = tuple(int(v) for v in rng.integers(0, 256, 3))
        cv2.circle(img, (int(rng.integers(0, w)), int(rng.integers(0, h))), int(rng.integers(10, 150)), c, -1)
    ok, buf = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, 90,
                                         cv2.IMWRITE_JPEG_SAMPLING_FACTOR, cv2.IMWRITE_JPEG_SAMPLING_FACTOR_420])
    assert ok
    data = buf.tobytes()
    x0, y0 = rng.uniform(0, w - 400, 32), rng.uniform(0, h - 400, 32)
    boxes = np.stack([x0, y0, x0 + rng.uniform(60, 400, 32), y0 + rng.uniform(60, 400, 32)], axis=1)
    cam = kpe_node.Camera([1000.0, 0, 960, 0, 1000.0, 540, 0, 0, 1], [], "", w, h)

    def ours():
        pixels, encoding = kpe_node.decode_image(data, "jpeg")
        return crops.crops(cam, pixels, boxes, encoding=encoding)

    def opencv():
        return opencv_crops(cv2.imdecode(buf, cv2.IMREAD_COLOR), boxes)

    decode_s = best(lambda: kpe_node.decode_image(data, "jpeg"))
    cv_decode_s = best(lambda: cv2.imdecode(buf, cv2.IMREAD_COLOR))
    ours_s, cv_s = best(ours), best(opencv)
    return {
        "jpeg_1080p_decode_ms": decode_s * 1e3,
        "opencv_imdecode_1080p_ms": cv_decode_s * 1e3,
        "jpeg_decode_32_crops_ms": ours_s * 1e3,
        "opencv_imdecode_32_warpaffine_ms": cv_s * 1e3,
        "jpeg_frame_speed_vs_opencv": cv_s / ours_s,
    }


def main():
    cv2.setNumThreads(1)
    rng = np.random.default_rng(1)
    boxes = boxes64(rng)
    image = rng.integers(0, 256, (H, W, 3), dtype=np.uint8)
    cam = kpe_node.Camera([FX, 0, CX, 0, FY, CY, 0, 0, 1], [], "", W, H)
    enc = kpe_node.Encoder({"lens": "pinhole", "num_frequencies": L})
    crops = kpe_node.Encoder({"crops.enabled": True, "crops.height": 224, "crops.width": 224,
                              "crops.interpolation": "bicubic", "mode": "sparse"})
    numpy_s = best(lambda: paper_numpy(boxes))
    ours_s = best(lambda: enc.encode(cam, boxes))
    cv_s = best(lambda: opencv_crops(image, boxes))
    ours_crops_s = best(lambda: crops.crops(cam, image, boxes))
    frame = compressed_frame(rng, crops)
    r = {
        "encode_64_boxes_us": ours_s * 1e6,
        "paper_numpy_64_boxes_us": numpy_s * 1e6,
        "encode_speedup_vs_numpy": numpy_s / ours_s,
        "bicubic_crops_64_us": ours_crops_s * 1e6,
        "opencv_warpaffine_cubic_64_us": cv_s * 1e6,
        "crops_speed_vs_opencv": cv_s / ours_crops_s,
        **frame,
    }
    if "--json" in sys.argv:
        print(json.dumps(r))
    else:
        for k, v in r.items():
            print(f"{k}: {v:.2f}")


if __name__ == "__main__":
    main()
