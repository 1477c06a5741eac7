"""RIHS01 type hashes by an implementation kpe_node did not write: zenoh-ros2-sdk's (PyPI),
which computes them from `.msg` text as rosidl does, for rmw_zenoh keys.

usage: type_hash_peer.py DEFS.json   DEFS: {"messages": {type: {pkg/msg/Type: definition}},
                                     the type's own definition and each one it uses;
                                     "services": {pkg/srv/Name: {"request", "response",
                                     "deps": {pkg/msg/Type: definition}}}};
                                     prints {type or service: hash} as JSON
"""

import json
import sys

from zenoh_ros2_sdk.utils import compute_service_type_hash, compute_type_hash_from_msg


def main(path):
    with open(path) as f:
        defs = json.load(f)
    out = {}
    for name, texts in defs["messages"].items():
        deps = {k: v for k, v in texts.items() if k != name}
        out[name] = compute_type_hash_from_msg(name, texts[name], deps)
    for name, s in defs["services"].items():
        # An empty request (GetState) is a comment line to the SDK, which refuses blank text.
        out[name] = compute_service_type_hash(name, s["request"] or "# (empty)\n", s["response"], s["deps"])
    print(json.dumps(out))


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
