"""Reads a `kpe_node record` file with rosbags (AnyReader, rosbag2's MCAP reader) and
mcap-ros2-support, and prints per-topic counts as JSON; checks every message decodes.

usage: check_record.py FILE.mcap
"""

import json
import sys
from pathlib import Path

from mcap_ros2.reader import read_ros2_messages
from rosbags.highlevel import AnyReader


def main():
    path = Path(sys.argv[1])
    counts, stamps = {}, {}
    with AnyReader([path]) as r:
        for conn, _, raw in r.messages(connections=r.connections):
            msg = r.deserialize(raw, conn.msgtype)
            counts[conn.topic] = counts.get(conn.topic, 0) + 1
            stamps.setdefault(conn.topic, set()).add((msg.header.stamp.sec, msg.header.stamp.nanosec))
        qos = {c.topic: c.ext.offered_qos_profiles for c in r.connections}
    n2 = {}
    for m in read_ros2_messages(str(path)):
        n2[m.channel.topic] = n2.get(m.channel.topic, 0) + 1
    assert n2 == counts, (n2, counts)
    assert all(len(q) == 1 and q[0].reliability is not None for q in qos.values()), qos
    print(json.dumps({"counts": counts, "distinct_stamps": {t: len(s) for t, s in stamps.items()}}))


if __name__ == "__main__":
    main()
