"""A reader of kpe_node's shared-memory frames written from SPEC section 6 alone (struct
formats from its field list, no code of the project's), to check the project's own consumer
(examples/python/kpe_consumer.py) against: both must read every frame the same.

parse(header: bytes, payload: bytes) -> dict of the header fields and the blocks as lists.
"""

import struct

# magic, version, sequence, stamp_sec, stamp_nanosec, image_width, image_height; fx, fy,
# cx, cy; num_rois .. reserved (12 u32); five u64 offsets; frame_id (64 bytes, NUL padded).
HEADER = struct.Struct("<IIQiIII4d12I5Q64s")
NAMES = ("magic version sequence stamp_sec stamp_nanosec image_width image_height fx fy cx cy "
         "num_rois num_frequencies encoding flags sparse_len dense_channels dense_height "
         "dense_width crop_height crop_width crop_pixel_format reserved rois_offset "
         "angles_offset sparse_offset dense_offset crops_offset frame_id").split()
ROI = struct.Struct("<4dII")  # x_min, y_min, x_max, y_max; flags; index (40 bytes)
BYTES_PER_PIXEL = {0: 0, 1: 1, 2: 3, 3: 3, 4: 4, 5: 4, 6: 2}
TENSOR_CHANNELS = {7: 3, 8: 1}
assert HEADER.size == 216 and ROI.size == 40


def floats(payload, offset, count):
    assert offset % 64 == 0 and offset + 4 * count <= len(payload), (offset, count, len(payload))
    return list(struct.unpack_from(f"<{count}f", payload, offset))


def parse(header, payload):
    h = dict(zip(NAMES, HEADER.unpack(header[:HEADER.size])))
    assert h["magic"] == 0x3045504B and h["version"] == 1 and h["reserved"] == 0, h
    h["frame_id"] = h["frame_id"].rstrip(b"\0")
    n = h["num_rois"]
    assert h["rois_offset"] % 64 == 0 and h["rois_offset"] + n * ROI.size <= len(payload)
    h["rois"] = [ROI.unpack_from(payload, h["rois_offset"] + i * ROI.size) for i in range(n)]
    h["angles"] = floats(payload, h["angles_offset"], n * 10)
    h["sparse"] = floats(payload, h["sparse_offset"], n * h["sparse_len"])
    dense = h["dense_channels"] * h["dense_height"] * h["dense_width"]
    h["dense"] = floats(payload, h["dense_offset"], n * dense)
    fmt, ch, cw = h["crop_pixel_format"], h["crop_height"], h["crop_width"]
    if fmt in TENSOR_CHANNELS:
        h["crops"] = floats(payload, h["crops_offset"], n * TENSOR_CHANNELS[fmt] * ch * cw)
    elif BYTES_PER_PIXEL.get(fmt, 0):
        size = n * ch * cw * BYTES_PER_PIXEL[fmt]
        assert h["crops_offset"] % 64 == 0 and h["crops_offset"] + size <= len(payload)
        h["crops"] = payload[h["crops_offset"]:h["crops_offset"] + size]
    return h
