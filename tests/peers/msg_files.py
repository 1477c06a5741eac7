"""Parses msgs/msg/*.msg with rosbags (as colcon's rosidl would see them) and checks the fields
against SPEC §4, written out here.

usage: msg_files.py MSG_DIR
"""

import sys
from pathlib import Path

from rosbags.typesys import get_types_from_msg

SPEC = {
    "RoiEncoding": [
        ("id", "string"), ("x_min", "float64"), ("y_min", "float64"), ("x_max", "float64"),
        ("y_max", "float64"), ("clipped", "bool"), ("angles", "float32[]"), ("sparse", "float32[]"),
        ("dense_channels", "uint32"), ("dense_height", "uint32"), ("dense_width", "uint32"),
        ("dense", "float32[]"), ("crop", "sensor_msgs/msg/Image"),
    ],
    "RoiEncodingArray": [
        ("header", "std_msgs/msg/Header"), ("image_width", "uint32"), ("image_height", "uint32"),
        ("fx", "float64"), ("fy", "float64"), ("cx", "float64"), ("cy", "float64"),
        ("distortion_model", "string"), ("encoding", "string"), ("dense_layout", "string"),
        ("num_frequencies", "uint8"), ("rois", "kpe_msgs/msg/RoiEncoding[]"),
    ],
}


def type_text(node):
    kind, detail = node
    if kind.name == "BASE":
        return detail[0]
    if kind.name == "NAME":
        return detail
    if kind.name == "SEQUENCE":
        return type_text(detail[0]) + "[]"
    raise AssertionError(f"unexpected node {node}")


def main():
    directory = Path(sys.argv[1])
    for name, want in SPEC.items():
        path = directory / f"{name}.msg"
        types = get_types_from_msg(path.read_text(), f"kpe_msgs/msg/{name}")
        consts, fields = types[f"kpe_msgs/msg/{name}"]
        got = [(f, type_text(t)) for f, t in fields]
        assert got == want, f"{path}:\n got  {got}\n want {want}"
        assert not consts, consts
        for line in path.read_text().splitlines():
            if line.strip() and not line.startswith("#"):
                assert "#" in line, f"{path}: field without a comment: {line!r}"
        print(f"ok {name}: {len(got)} fields as SPEC §4")


if __name__ == "__main__":
    main()
