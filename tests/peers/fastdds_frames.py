"""Frames for the Fast DDS peer (fastdds_peer.cpp), and the check of what it received.
Serialization only, with Cyclone DDS's Python binding (XCDR1, as ROS 2 sends); no DDS
traffic from this process.

  make N FILE      warm-up frames ('C', 'D', older), then N frames: each a camera info ('c') and detections ('d') record
  check N FILE     the encodings the peer wrote: N frames, once, in order, each ROI in f64
"""
import struct
import sys

import dds_peer as P
import dds_types as T

L = 4  # the node's default num_frequencies


def frames(n):
    for i in range(n):
        s = P.stamp_of(i)
        yield P.camera_info(s), P.detections(s, i)


WARM_UP = 200  # frames the peer may send, one by one, until an encoding comes back


def make(n, path):
    """Warm-up frames ('C', 'D', stamped 9 hours before the first checked one: the node
    encodes no frame older than one it encoded), then the N checked frames ('c', 'd')."""
    warm = ((P.camera_info(P.stamp_of(k - 10**6)), P.detections(P.stamp_of(k - 10**6), k)) for k in range(WARM_UP))
    with open(path, "wb") as f:
        for kinds, pairs in ((b"CD", warm), (b"cd", frames(n))):
            for info, det in pairs:
                for kind, msg in zip((kinds[:1], kinds[1:]), (info, det)):
                    cdr = msg.serialize(use_version_2=False)
                    f.write(kind + struct.pack("<I", len(cdr)) + cdr)


def received(path):
    with open(path, "rb") as f:
        data = f.read()
    out, at = [], 0
    while at < len(data):
        (n,) = struct.unpack_from("<I", data, at)
        out.append(T.RoiEncodingArray.deserialize(data[at + 4:at + 4 + n]))
        at += 4 + n
    return out


def check(n, path):
    msgs = received(path)
    stamps = [(m.header.stamp.sec, m.header.stamp.nanosec) for m in msgs]
    want = [(P.stamp_of(i).sec, P.stamp_of(i).nanosec) for i in range(n)]
    missing = [i for i, w in enumerate(want) if w not in stamps]
    assert stamps == want, f"{len(stamps)} encodings, not {n} once and in order; missing frames {missing}"
    checked = P.mostly_checked(sum(P.check_message(m, info, det, L) for m, (info, det) in zip(msgs, frames(n))), msgs)
    print(f"ok {n} frames from Fast DDS, once and in order, {checked} ROIs against f64", flush=True)


if __name__ == "__main__":
    {"make": make, "check": check}[sys.argv[1]](int(sys.argv[2]), sys.argv[3])
