"""Compressed camera images published from Cyclone DDS (PyPI) for `kpe_node record`, and the
recording checked against what was sent. Run `send` only inside a private network namespace.

usage:
  compressed_record_peer.py send DIR N   N images (JPEG and PNG by OpenCV, as
                                         compressed_image_transport names them) on
                                         /camera/image_raw/compressed, reliable, once the
                                         recorder matched; each one's CDR saved in DIR;
                                         "sent N" once every one is acknowledged
  compressed_record_peer.py check OUT.mcap DIR   every sent image is in the recording with
                                         the same CDR bytes (read by mcap, decoded by rosbags)
"""

import os
import sys

import cv2
import numpy as np
from cyclonedds.domain import DomainParticipant

import dds_types as T
from dds_peer import RELIABLE, acknowledged, has_match, stamp_of, wait_until, writer

TOPIC = "/camera/image_raw/compressed"


def image(i):
    rng = np.random.default_rng(i)
    img = cv2.GaussianBlur(rng.integers(0, 256, (97, 131, 3), dtype=np.uint8), (5, 5), 0)
    if i % 2:
        return "bgr8; png compressed bgr8", cv2.imencode(".png", img)[1].tobytes()
    return "rgb8; jpeg compressed bgr8", cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, 80])[1].tobytes()


def send(d, n):
    dp = DomainParticipant()
    w = writer(dp, "rt" + TOPIC, T.CompressedImage, RELIABLE)
    wait_until("the recorder's subscription", lambda: has_match(w, "subscriptions"), 60)
    for i in range(n):
        fmt, data = image(i)
        msg = T.CompressedImage(header=T.Header(stamp=stamp_of(i), frame_id="cam"), format=fmt, data=list(data))
        with open(os.path.join(d, f"{i}.cdr"), "wb") as f:
            f.write(msg.serialize())
        w.write(msg)
    assert acknowledged(w, 30), "not acknowledged"
    print(f"sent {n}", flush=True)


def check(path, d):
    from mcap.reader import make_reader
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    with open(path, "rb") as f:
        got = [m.data for _, c, m in make_reader(f).iter_messages(topics=[TOPIC])]
    sent = [open(os.path.join(d, f), "rb").read() for f in sorted(os.listdir(d), key=lambda x: int(x.split(".")[0]))]
    assert len(got) == len(sent), (len(got), len(sent))
    for i, (a, b) in enumerate(zip(got, sent)):
        # Cyclone may pad its serialisation to a multiple of 4 bytes; the message is the same.
        assert a == b or (b.startswith(a) and set(b[len(a):]) <= {0} and len(b) - len(a) < 4), (i, len(a), len(b))
        m = ts.deserialize_cdr(a, "sensor_msgs/msg/CompressedImage")
        fmt, data = image(i)
        assert m.format == fmt and bytes(m.data) == data and m.header.stamp.sec == stamp_of(i).sec, i
    print(f"recorded {len(got)} compressed images, bytes as sent", flush=True)


if __name__ == "__main__":
    if len(sys.argv) == 4 and sys.argv[1] == "send":
        send(sys.argv[2], int(sys.argv[3]))
    elif len(sys.argv) == 4 and sys.argv[1] == "check":
        check(sys.argv[2], sys.argv[3])
    else:
        sys.exit(__doc__)
