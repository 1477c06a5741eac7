"""Independent CDR peer: decodes kpe_node's messages with rosbags and mcap-ros2-support, and
encodes the same values with mcap-ros2-support for kpe_node to decode.

usage: cdr_peer.py CASES.json OUT.json
CASES.json: [{"type": "pkg/msg/T", "schema": ros2msg text, "cdr": hex, "values": {...}}]
OUT.json:   the same cases with "cdr" replaced by mcap-ros2-support's encoding of "values".
"""

import dataclasses
import json
import sys

import numpy as np
from mcap_ros2._dynamic import generate_dynamic, serialize_dynamic
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

SEPARATOR = "=" * 80 + "\n"


def sections(type_name, schema):
    """(full name, text) of each definition in a ros2msg schema."""
    parts = schema.split(SEPARATOR)
    out = [(type_name, parts[0])]
    for part in parts[1:]:
        head, _, body = part.partition("\n")
        assert head.startswith("MSG: "), head
        pkg, name = head[5:].strip().split("/")
        out.append((f"{pkg}/msg/{name}", body))
    return out


def plain(v):
    """A decoded message as plain JSON-like values, whichever library produced it."""
    if isinstance(v, (bytes, bytearray)):
        return list(v)
    if isinstance(v, np.ndarray):
        return [plain(x) for x in v.tolist()]
    if isinstance(v, (list, tuple)):
        return [plain(x) for x in v]
    if isinstance(v, (np.floating,)):
        return float(v)
    if isinstance(v, (np.integer,)):
        return int(v)
    if dataclasses.is_dataclass(v):
        # ROS field names are lower case and constants (DiagnosticStatus.OK, ...) upper case.
        return {f.name: plain(getattr(v, f.name)) for f in dataclasses.fields(v) if f.name.islower() and not f.name.startswith("_")}
    if hasattr(v, "__slots__"):
        return {k: plain(getattr(v, k)) for k in v.__slots__ if k.islower() and not k.startswith("_")}
    return v


def same(a, b, path):
    """Exact equality, except that float32 fields compare at float32 precision."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and set(a) == set(b), f"{path}: fields {sorted(a)} vs {sorted(b)}"
        for k in a:
            same(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), f"{path}: length {len(a)} vs {len(b) if isinstance(b, list) else b}"
        for i, (x, y) in enumerate(zip(a, b)):
            same(x, y, f"{path}[{i}]")
    elif isinstance(a, bool) or isinstance(b, bool):
        assert a == b and isinstance(a, bool) == isinstance(b, bool), f"{path}: {a!r} vs {b!r}"
    elif isinstance(a, float) or isinstance(b, float):
        assert a == b or np.float32(a) == np.float32(b), f"{path}: {a!r} vs {b!r}"
    else:
        assert a == b, f"{path}: {a!r} vs {b!r}"


def main():
    cases = json.load(open(sys.argv[1]))
    out = []
    for case in cases:
        name, schema, raw = case["type"], case["schema"], bytes.fromhex(case["cdr"])
        store = get_typestore(Stores.EMPTY)
        types = {}
        for full, text in sections(name, schema):
            types.update(get_types_from_msg(text, full))
        store.register(types)
        by_rosbags = plain(store.deserialize_cdr(raw, name))
        by_mcap = plain(generate_dynamic(name, schema)[name](raw))
        same(case["values"], by_rosbags, f"{name} (rosbags)")
        same(case["values"], by_mcap, f"{name} (mcap-ros2-support)")
        encoded = serialize_dynamic(name, schema)[name](case["values"])
        out.append({"type": name, "values": case["values"], "cdr": bytes(encoded).hex()})
        print(f"ok {name}: {len(raw)} bytes decoded by rosbags and mcap-ros2-support")
    json.dump(out, open(sys.argv[2], "w"))


if __name__ == "__main__":
    main()
