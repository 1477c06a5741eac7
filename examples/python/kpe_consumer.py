#!/usr/bin/env python3
"""Reads kpe_node's frames from shared memory (iceoryx2) and views every block in place.

    pip install iceoryx2==0.10.0 numpy
    python3 examples/python/kpe_consumer.py [--service kpe/encodings] [--frames N]

Each frame is an iceoryx2 sample: a `KpeFrameHeader` user header (216 bytes) and a byte
payload holding the blocks at the header's offsets (SPEC §6). `frame_arrays` returns numpy
views of those bytes; nothing is copied. Keep the sample alive while you use the arrays, and
drop it (`sample.delete()`) soon: the publisher reuses it once every subscriber let go.
"""

import argparse
import ctypes
import sys
import time

import iceoryx2 as iox2
import numpy as np

MAGIC = 0x3045504B  # "KPE0"
ENCODINGS = ["kpe", "image_location", "camconv", "ray"]
# crop_pixel_format -> (name, channels, numpy dtype)
PIXEL_FORMATS = {
    1: ("mono8", 1, np.uint8),
    2: ("rgb8", 3, np.uint8),
    3: ("bgr8", 3, np.uint8),
    4: ("rgba8", 4, np.uint8),
    5: ("bgra8", 4, np.uint8),
    6: ("mono16", 1, np.uint16),
}
# crops.format: tensor -> (name, channels); float32, channel-planar (N, C, H, W)
TENSOR_FORMATS = {7: ("rgb tensor", 3), 8: ("mono tensor", 1)}


class KpeFrameHeader(ctypes.Structure):
    """The iceoryx2 user header; the field order and types are a public interface."""

    _fields_ = [
        ("magic", ctypes.c_uint32),
        ("version", ctypes.c_uint32),
        ("sequence", ctypes.c_uint64),
        ("stamp_sec", ctypes.c_int32),
        ("stamp_nanosec", ctypes.c_uint32),
        ("image_width", ctypes.c_uint32),
        ("image_height", ctypes.c_uint32),
        ("fx", ctypes.c_double),
        ("fy", ctypes.c_double),
        ("cx", ctypes.c_double),
        ("cy", ctypes.c_double),
        ("num_rois", ctypes.c_uint32),
        ("num_frequencies", ctypes.c_uint32),
        ("encoding", ctypes.c_uint32),
        ("flags", ctypes.c_uint32),
        ("sparse_len", ctypes.c_uint32),
        ("dense_channels", ctypes.c_uint32),
        ("dense_height", ctypes.c_uint32),
        ("dense_width", ctypes.c_uint32),
        ("crop_height", ctypes.c_uint32),
        ("crop_width", ctypes.c_uint32),
        ("crop_pixel_format", ctypes.c_uint32),
        ("reserved", ctypes.c_uint32),
        ("rois_offset", ctypes.c_uint64),
        ("angles_offset", ctypes.c_uint64),
        ("sparse_offset", ctypes.c_uint64),
        ("dense_offset", ctypes.c_uint64),
        ("crops_offset", ctypes.c_uint64),
        ("frame_id", ctypes.c_char * 64),
    ]

    @staticmethod
    def type_name() -> str:
        # Must equal the Rust type's iceoryx2 type name, or the service will not open.
        return "KpeFrameHeader"


assert ctypes.sizeof(KpeFrameHeader) == 216 and ctypes.alignment(KpeFrameHeader) == 8

# One ROI record: 40 bytes, little endian.
ROI_DTYPE = np.dtype(
    [("x_min", "<f8"), ("y_min", "<f8"), ("x_max", "<f8"), ("y_max", "<f8"), ("flags", "<u4"), ("index", "<u4")]
)
assert ROI_DTYPE.itemsize == 40


def open_subscriber(service="kpe/encodings", max_subscribers=8, buffer_size=2):
    """Opens (or creates, if kpe_node is not up yet) the service with kpe_node's settings."""
    iox2.set_log_level_from_env_or(iox2.LogLevel.Error)
    node = iox2.NodeBuilder.new().create(iox2.ServiceType.Ipc)
    svc = (
        node.service_builder(iox2.ServiceName.new(service))
        .publish_subscribe(iox2.Slice[ctypes.c_uint8])
        .user_header(KpeFrameHeader)
        .payload_alignment(iox2.Alignment.new(64))
        .max_subscribers(max_subscribers)
        .subscriber_max_buffer_size(buffer_size)
        .open_or_create()
    )
    sub = svc.subscriber_builder().buffer_size(buffer_size).create()
    return node, svc, sub


def frame_arrays(sample):
    """(header, dict of numpy views) for one sample; raises ValueError on a bad frame."""
    h = sample.user_header().contents
    if h.magic != MAGIC or h.version != 1:
        raise ValueError(f"not a kpe_node v1 frame (magic {h.magic:#x}, version {h.version})")
    payload = sample.payload()
    buf = payload.as_memory_view().cast("B")  # the shared memory itself
    n = h.num_rois

    def view(dtype, offset, count, shape):
        end = offset + count * np.dtype(dtype).itemsize
        if offset % 64 or end > len(buf):
            raise ValueError(f"block at {offset}+{end - offset} outside the {len(buf)}-byte payload")
        return np.frombuffer(buf, dtype=dtype, count=count, offset=offset).reshape(shape)

    out = {
        "rois": view(ROI_DTYPE, h.rois_offset, n, (n,)),
        "angles": view("<f4", h.angles_offset, n * 10, (n, 5, 2)),
        "sparse": view("<f4", h.sparse_offset, n * h.sparse_len, (n, h.sparse_len)),
    }
    c, dh, dw = h.dense_channels, h.dense_height, h.dense_width
    shape = (n, dh, dw, c) if h.flags & 1 else (n, c, dh, dw)
    out["dense"] = view("<f4", h.dense_offset, n * c * dh * dw, shape)
    ch_, cw = h.crop_height, h.crop_width
    if h.crop_pixel_format in PIXEL_FORMATS:
        _, ch, dt = PIXEL_FORMATS[h.crop_pixel_format]
        out["crops"] = view(dt, h.crops_offset, n * ch_ * cw * ch, (n, ch_, cw, ch))
    elif h.crop_pixel_format in TENSOR_FORMATS:
        # Ready for a network: torch.from_numpy(out["crops"]) is an (N, C, H, W) tensor
        # over the same shared memory, no copy (read-only: copy it before editing in place).
        _, ch = TENSOR_FORMATS[h.crop_pixel_format]
        out["crops"] = view("<f4", h.crops_offset, n * ch * ch_ * cw, (n, ch, ch_, cw))
    elif h.crop_pixel_format:
        raise ValueError(f"unknown crop_pixel_format {h.crop_pixel_format}")
    return h, out


def summary(h, arrays):
    enc = ENCODINGS[h.encoding] if h.encoding < len(ENCODINGS) else h.encoding
    parts = [
        f"#{h.sequence} {h.stamp_sec}.{h.stamp_nanosec:09d} {h.frame_id.decode(errors='replace')!r}",
        f"{h.image_width}x{h.image_height} f=({h.fx:.1f},{h.fy:.1f}) c=({h.cx:.1f},{h.cy:.1f})",
        f"{h.num_rois} ROIs {enc} L={h.num_frequencies} sparse{list(arrays['sparse'].shape)} dense{list(arrays['dense'].shape)}",
    ]
    if "crops" in arrays:
        name = {**PIXEL_FORMATS, **TENSOR_FORMATS}[h.crop_pixel_format][0]
        parts.append(f"crops{list(arrays['crops'].shape)} {name}")
    return " | ".join(parts)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--service", default="kpe/encodings")
    ap.add_argument("--max-subscribers", type=int, default=8)
    ap.add_argument("--buffer-size", type=int, default=2)
    ap.add_argument("--frames", type=int, default=0, help="stop after this many frames (0: run until Ctrl-C)")
    args = ap.parse_args()
    node, _svc, sub = open_subscriber(args.service, args.max_subscribers, args.buffer_size)
    print(f"listening on {args.service}", flush=True)
    got = 0
    try:
        while args.frames == 0 or got < args.frames:
            sample = sub.receive()
            if sample is None:
                node.wait(iox2.Duration.from_millis(5))
                continue
            try:
                h, arrays = frame_arrays(sample)
                print(summary(h, arrays), flush=True)
            except ValueError as e:
                print(f"skipped a frame: {e}", file=sys.stderr)
            finally:
                sample.delete()
            got += 1
    except KeyboardInterrupt:
        pass
    # A node that ends cleanly releases its port at once; a killed one is cleaned by the publisher.
    del sub
    return 0


if __name__ == "__main__":
    sys.exit(main())
