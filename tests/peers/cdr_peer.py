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
from rosbags.interfaces import Nodetype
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


def same(store, a, b, path, node):
    """Exact equality, field by field by the type's definition in `store`: float32 fields at
    float32 precision (JSON carries the shortest decimal of the f32), everything else exact."""
    kind, desc = node
    if kind == Nodetype.NAME:
        fields = store.fielddefs[desc][1]
        names = [f for f, _ in fields]
        assert isinstance(a, dict) and isinstance(b, dict), f"{path}: {a!r} vs {b!r}"
        assert set(a) == set(b) == set(names), f"{path}: fields {sorted(a)} vs {sorted(b)} vs {sorted(names)}"
        for f, sub in fields:
            same(store, a[f], b[f], f"{path}.{f}", sub)
    elif kind in (Nodetype.ARRAY, Nodetype.SEQUENCE):
        elem, count = desc
        assert isinstance(a, list) and isinstance(b, list) and len(a) == len(b), f"{path}: length {a!r} vs {b!r}"
        assert kind == Nodetype.SEQUENCE or len(a) == count, f"{path}: {len(a)} of {count}"
        for i, (x, y) in enumerate(zip(a, b)):
            same(store, x, y, f"{path}[{i}]", elem)
    else:
        base = desc[0]
        if base == "float32":
            assert np.float32(a) == np.float32(b), f"{path}: {a!r} vs {b!r}"
        elif base == "bool":
            assert a is b, f"{path}: {a!r} vs {b!r}"
        else:
            assert type(a) is type(b) and a == b, f"{path} ({base}): {a!r} vs {b!r}"


def typestore(name, schema):
    """rosbags' own definitions when it has the type (the standard messages: independent of
    kpe_node's schema text), else the type registered from `schema` (vision_msgs, kpe_msgs)."""
    builtin = get_typestore(Stores.ROS2_HUMBLE)
    if name in builtin.types:
        return builtin, "rosbags' built-in definition"
    store = get_typestore(Stores.EMPTY)
    types = {}
    for full, text in sections(name, schema):
        types.update(get_types_from_msg(text, full))
    store.register(types)
    return store, "the schema"


def main():
    cases = json.load(open(sys.argv[1]))
    out = []
    for case in cases:
        name, schema, raw = case["type"], case["schema"], bytes.fromhex(case["cdr"])
        store, source = typestore(name, schema)
        by_rosbags = plain(store.deserialize_cdr(raw, name))
        by_mcap = plain(generate_dynamic(name, schema)[name](raw))
        root = (Nodetype.NAME, name)
        same(store, case["values"], by_rosbags, f"{name} (rosbags, {source})", root)
        same(store, case["values"], by_mcap, f"{name} (mcap-ros2-support)", root)
        encoded = serialize_dynamic(name, schema)[name](case["values"])
        out.append({"type": name, "values": case["values"], "cdr": bytes(encoded).hex()})
        print(f"ok {name}: {len(raw)} bytes decoded by rosbags ({source}) and mcap-ros2-support")
    json.dump(out, open(sys.argv[2], "w"))


if __name__ == "__main__":
    main()
