"""kpe_node started with rclcpp QoS overrides from a parameter file, seen from Cyclone DDS
(PyPI). Run only inside a private network namespace (tests/scripts/node_qos_overrides.sh).

usage: qos_override_peer.py READY_FILE N

The peer's camera info writer is reliable and transient local (a latched camera info, as
camera drivers publish it) and writes once, before the node exists; then it writes READY_FILE.
The node's parameter file sets
`qos_overrides./camera/camera_info.subscription.{reliability: reliable, durability:
transient_local}`. Checks: the node's camera info reader, as discovery announces it, is
reliable and transient local while its detections reader keeps `qos.input`'s best effort; the
latched camera info reaches it (N frames of detections come back encoded against it, each ROI
checked in f64).
"""

import sys
import time

from cyclonedds.builtin import BuiltinDataReader, BuiltinTopicDcpsSubscription
from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.util import duration

import dds_types as T
from dds_peer import KEEP_ALL, RELIABLE, camera_info, check_message, detections, has_match, reader, stamp_of, valid, wait_until, writer

LATCHED = Qos(
    Policy.Reliability.Reliable(duration(seconds=1)),
    Policy.Durability.TransientLocal,
    Policy.History.KeepLast(1),
    Policy.DataRepresentation(use_cdrv0_representation=True),
)


def main(ready, n):
    dp = DomainParticipant()
    info = camera_info(stamp_of(0))
    info_w = writer(dp, "rt/camera/camera_info", T.CameraInfo, LATCHED)
    info_w.write(info)
    det_w = writer(dp, "rt/detections", T.Detection2DArray, RELIABLE)
    enc_r = reader(dp, "rt/kpe/encodings", T.RoiEncodingArray, KEEP_ALL)
    subs = BuiltinDataReader(dp, BuiltinTopicDcpsSubscription)
    with open(ready, "w") as f:  # a FIFO the script is blocked reading
        f.write("latched\n")
    seen = {}

    def node_subscribed():
        for s in subs.take(N=100):
            # The peer itself has no readers on these topics: any is the node's.
            if s.topic_name in ("rt/camera/camera_info", "rt/detections"):
                seen[s.topic_name] = s.qos
        return len(seen) == 2

    wait_until("the node's subscriptions in discovery", node_subscribed, 60, lambda: str(list(seen)))
    ci, de = seen["rt/camera/camera_info"], seen["rt/detections"]
    assert isinstance(ci[Policy.Reliability], Policy.Reliability.Reliable), ci
    assert ci[Policy.Durability] == Policy.Durability.TransientLocal, ci
    assert de[Policy.Reliability] == Policy.Reliability.BestEffort, de
    assert de[Policy.Durability] == Policy.Durability.Volatile, de
    wait_until("matches", lambda: has_match(det_w, "subscriptions") and has_match(enc_r, "publications"), 60)
    # Our reader matching the node's writer does not mean the node's writer has matched our
    # reader yet (an encoding published before that is not owed to us): warm-up frames,
    # one at a time, until an encoding comes back. Their stamps precede those checked (the
    # node takes stamps in order).
    def came_back():
        det = detections(stamp_of(0), 0, 8)
        det.header.stamp = stamp_of(1 + len(warm))
        warm.append(det)
        det_w.write(det)
        end = time.monotonic() + 0.2
        while time.monotonic() < end:
            if valid(enc_r.take(N=100)):
                return True
            time.sleep(0.01)
        return False

    warm = []
    wait_until("a first encoding back", came_back, 60, lambda: f"{len(warm)} warm-up frames sent")
    sent = {}
    for i in range(n):
        d = detections(stamp_of(0), i, 8)
        d.header.stamp = stamp_of(1000 + i)
        for x in d.detections:
            x.header.stamp = stamp_of(1000 + i)
        sent[(d.header.stamp.sec, d.header.stamp.nanosec)] = d
        det_w.write(d)
    got = {}
    def take():
        for m in valid(enc_r.take(N=100)):
            k = (m.header.stamp.sec, m.header.stamp.nanosec)
            if k in sent:  # late warm-up encodings are not counted
                got[k] = m
        return len(got) >= n

    wait_until(f"{n} encodings", take, 60, lambda: f"{len(got)}")
    checked = sum(check_message(got[k], info, d, 4) for k, d in sent.items())
    assert checked >= 0.9 * sum(len(m.rois) for m in got.values()), checked
    print(f"qos overrides: camera info reader reliable + transient local, detections best effort; "
          f"latched camera info used by {len(got)} frames, {checked} ROIs checked", flush=True)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], int(sys.argv[2]))
