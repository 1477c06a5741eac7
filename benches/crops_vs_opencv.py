"""kpe_node's crops against OpenCV's on the same boxes, in one process, one core (issue 35):
32 boxes of 60-400 px (integer corners) from a 1920 x 1080 rgb8 image, each cropped to
224 x 224, for every interpolation the node offers:

- bilinear and bicubic: `Encoder.crops` (crops.interpolation bilinear | bicubic) against one
  `cv2.warpAffine(..., INTER_LINEAR | INTER_CUBIC, WARP_INVERSE_MAP)` per box, sampling the
  box at the crop's cell centres as the node's crop recipe does;
- area: `Encoder.crops` (crops.interpolation area) against `cv2.resize(box, INTER_AREA)`.

The node's call also encodes the 32 boxes (sparse, L = 4: microseconds, included). Figures
are output bytes per second (32 x 224 x 224 x 3 bytes per call), best of at least five
repeats over 1 s each; the ratio is the node's rate over OpenCV's (>= 1: at least as fast).

usage: taskset -c 0 PYTHON benches/crops_vs_opencv.py [--json]
  PYTHON: a Python with the package and OpenCV, e.g. the tests' venv after
  `target/tmp/python-package/bin/pip install opencv-python-headless`.
"""

import json
import sys

import cv2
import numpy as np

import kpe_node
from python_package import best  # the same timing as the package bench (benches/)

W, H, SIZE, N = 1920, 1080, 224, 32


def boxes(rng):
    side = rng.integers(60, 401, (N, 2))
    x0 = rng.integers(0, W - side[:, 0])
    y0 = rng.integers(0, H - side[:, 1])
    return np.stack([x0, y0, x0 + side[:, 0], y0 + side[:, 1]], axis=1).astype(np.float64)


def opencv(image, bxs, interpolation):
    out = []
    for x0, y0, x1, y1 in bxs:
        if interpolation == "area":
            box = image[int(y0):int(y1), int(x0):int(x1)]
            out.append(cv2.resize(box, (SIZE, SIZE), interpolation=cv2.INTER_AREA))
            continue
        sx, sy = (x1 - x0) / SIZE, (y1 - y0) / SIZE
        m = np.array([[sx, 0, x0 + 0.5 * sx - 0.5], [0, sy, y0 + 0.5 * sy - 0.5]])
        flag = cv2.INTER_LINEAR if interpolation == "bilinear" else cv2.INTER_CUBIC
        out.append(cv2.warpAffine(image, m, (SIZE, SIZE), flags=flag | cv2.WARP_INVERSE_MAP,
                                  borderMode=cv2.BORDER_REPLICATE))
    return out


def main():
    cv2.setNumThreads(1)
    rng = np.random.default_rng(35)
    # Smooth content (noise upsampled), as a camera sees: some resamplers skip flat spans.
    image = cv2.resize(rng.integers(0, 256, (H // 8, W // 8, 3), dtype=np.uint8), (W, H),
                       interpolation=cv2.INTER_LINEAR)
    bxs = boxes(rng)
    cam = kpe_node.Camera([1400.0, 0, W / 2, 0, 1400.0, H / 2, 0, 0, 1], [], "", W, H)
    out_bytes = N * SIZE * SIZE * 3
    rows = {}
    for interpolation in ("bilinear", "bicubic", "area"):
        enc = kpe_node.Encoder({"crops.enabled": True, "crops.height": SIZE, "crops.width": SIZE,
                                "crops.interpolation": interpolation, "mode": "sparse"})
        ours = best(lambda: enc.crops(cam, image, bxs))
        theirs = best(lambda: opencv(image, bxs, interpolation))
        rows[interpolation] = {
            "kpe_node_gb_per_s": out_bytes / ours / 1e9,
            "opencv_gb_per_s": out_bytes / theirs / 1e9,
            "ratio": theirs / ours,
        }
    if "--json" in sys.argv:
        print(json.dumps({"opencv": cv2.__version__, "crops": rows}, indent=1))
        return
    print(f"{N} boxes of 60-400 px from {W} x {H} rgb8 to {SIZE} x {SIZE}, one thread, OpenCV {cv2.__version__}")
    for name, r in rows.items():
        print(f"{name:9s} kpe_node {r['kpe_node_gb_per_s']:.2f} GB/s  OpenCV {r['opencv_gb_per_s']:.2f} GB/s  "
              f"ratio {r['ratio']:.2f}")


if __name__ == "__main__":
    main()
