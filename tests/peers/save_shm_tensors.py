"""Receives kpe_node's shared-memory frames through the example consumer and saves each
frame's crop tensors (crops.format: tensor), keyed by stamp, for crops_opencv.py check.

usage: save_shm_tensors.py SERVICE FRAMES OUT.npz
Prints "ready" once subscribed, then "saved N frames (formats ...)" at the end.
"""

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "examples" / "python"))
import iceoryx2 as iox2  # noqa: E402
from kpe_consumer import frame_arrays, open_subscriber  # noqa: E402


def main():
    service, expected, out = sys.argv[1], int(sys.argv[2]), sys.argv[3]
    node, _svc, sub = open_subscriber(service, max_subscribers=8, buffer_size=64)
    print("ready", flush=True)
    saved, formats = {}, set()
    deadline = time.monotonic() + 120
    while len(saved) < expected:
        if time.monotonic() > deadline:
            sys.exit(f"timed out with {len(saved)} of {expected} frames")
        sample = sub.receive()
        if sample is None:
            node.wait(iox2.Duration.from_millis(2))
            continue
        h, a = frame_arrays(sample)
        t = a["crops"]
        # A view of the shared memory: (N, C, H, W) float32, as torch.from_numpy would take it.
        assert t.dtype == np.float32 and t.ndim == 4 and t.shape[0] == h.num_rois, t.shape
        assert t.shape[1] == (3 if h.crop_pixel_format == 7 else 1), (t.shape, h.crop_pixel_format)
        saved[f"{h.stamp_sec}_{h.stamp_nanosec}"] = np.array(t)
        formats.add(h.crop_pixel_format)
        sample.delete()
    np.savez(out, **saved)
    print(f"saved {len(saved)} frames (formats {sorted(formats)})", flush=True)
    del sub


if __name__ == "__main__":
    main()
