"""Checks that a `kpe_node record` file holds, once each, every encoding a listener took from
the record's first on (tests/scripts/link_down.sh with RECORD=1: the recorder is a second
kpe_node process, so this is the node-to-node link through the outage). Frames are named by dds_peer.py's
stamp numbering.

usage: record_covers.py REC.mcap ARRIVED_LOG
"""

import sys

from mcap_ros2.reader import read_ros2_messages


def index_of(sec, nanosec):
    """dds_peer.py's frame number for a stamp (its stamp_of's inverse)."""
    return round((sec * 10**9 + nanosec - 1_750_000_000 * 10**9) / 33_333_333)


def main():
    rec, arrived_log = sys.argv[1], sys.argv[2]
    recorded = [
        index_of(m.ros_msg.header.stamp.sec, m.ros_msg.header.stamp.nanosec)
        for m in read_ros2_messages(rec, topics=["/kpe/encodings"])
    ]
    with open(arrived_log) as f:
        # Negative numbers are the publisher's warm-up frames, sent before the stream.
        listened = [i for i in (int(line.split()[0]) for line in f if line.strip()) if i >= 0]
    assert len(set(recorded)) == len(recorded), "an encoding recorded twice"
    assert recorded, "the record holds no encoding"
    # Owed to the recorder: every frame from the first it recorded on (the publisher's
    # warm-up waits for the listener only, and the node owes a subscription that matched
    # its writer late nothing from before).
    first = min(recorded)
    owed = [i for i in listened if i >= first]
    missing = sorted(set(owed) - set(recorded))
    assert not missing, f"{len(missing)} encodings the listener took are not in the record: {missing[:20]}"
    # (A warm-up frame first: the record holds the stream from its frame 0.)
    print(f"record: {len(recorded)} encodings, once each, from frame {max(first, 0)}; all {len(owed)} the listener "
          f"took from it on among them ({len(listened) - len(owed)} before it)")


if __name__ == "__main__":
    main()
