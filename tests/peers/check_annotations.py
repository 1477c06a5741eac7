"""Decodes a replay output's /kpe/annotations (foxglove_msgs/msg/ImageAnnotations) with
mcap-ros2-support from the file's own schema and checks it against the encodings.

usage: check_annotations.py OUT.mcap
One annotations message per encodings message, same stamp and log time; per ROI a LINE_LOOP
whose four points are the ROI region's corners in Foxglove's image coordinates (origin at the
top-left corner of the top-left pixel: ROS pixel centres + 0.5), and a label that starts with
the ROI id and gives the centre's angles in degrees.
"""

import math
import re
import sys

from mcap_ros2.reader import read_ros2_messages


def main():
    path = sys.argv[1]
    enc, ann = {}, {}
    for m in read_ros2_messages(path, topics=["/kpe/encodings", "/kpe/annotations"]):
        (enc if m.channel.topic == "/kpe/encodings" else ann)[m.log_time_ns] = m
    assert enc and sorted(enc) == sorted(ann), (len(enc), len(ann))
    schema = next(iter(ann.values())).schema
    assert schema.name == "foxglove_msgs/msg/ImageAnnotations", schema.name
    rois = 0
    for t, e in enc.items():
        a, e = ann[t].ros_msg, e.ros_msg
        assert (a.points[0].timestamp.sec, a.points[0].timestamp.nanosec) == (e.header.stamp.sec, e.header.stamp.nanosec) if e.rois else True
        assert len(a.points) == len(e.rois) == len(a.texts), (len(a.points), len(e.rois))
        for p, txt, r in zip(a.points, a.texts, e.rois):
            assert p.type == 2, p.type  # LINE_LOOP
            want = [(r.x_min, r.y_min), (r.x_max, r.y_min), (r.x_max, r.y_max), (r.x_min, r.y_max)]
            got = [(q.x - 0.5, q.y - 0.5) for q in p.points]
            assert all(abs(g - w) < 1e-9 for gp, wp in zip(got, want) for g, w in zip(gp, wp)), (got, want)
            m = re.fullmatch(re.escape(r.id) + r" \((-?[0-9.]+)°, (-?[0-9.]+)°\)", txt.text)
            assert m, txt.text
            for shown, angle in zip(m.groups(), r.angles[:2]):
                assert abs(float(shown) - math.degrees(angle)) <= 0.05 + 1e-9, (shown, angle)
            rois += 1
    assert rois > 0
    print(f"ok {len(ann)} annotation messages, {rois} ROI outlines and labels", flush=True)


if __name__ == "__main__":
    main()
