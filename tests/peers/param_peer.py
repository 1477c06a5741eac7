"""Calls kpe_node's parameter services as `ros2 param` does on each RMW, over the plain
rq/rr topics, from Cyclone DDS (PyPI). Run only inside a private network namespace.

usage: param_peer.py enhanced|cyclone N
  enhanced: requests as rmw_fastrtps_cpp writes them (identity in inline QoS);
  cyclone:  with rmw_cyclonedds_cpp's 16-byte header, which each reply must echo.
Checks: list_parameters gives N names, get_parameters the defaults, set_parameters takes a
valid runtime value (read back) and refuses an out-of-range one with a reason,
describe_parameters gives the table's descriptions, ranges and read-only flags (start-up
parameters and QoS overrides are read-only, as rclcpp marks them), get_parameter_types the
types, set_parameters_atomically refuses a set with one bad value whole and applies a good one.
"""

import sys

from cyclonedds.domain import DomainParticipant

import dds_types as T
from lifecycle_peer import Services
from dds_peer import pv_int


def main(layout, n):
    dp = DomainParticipant()
    s = Services(dp, layout, T.parameter_services(layout == "cyclone"))
    names = s.call("list_parameters").result.names
    assert len(names) == n and "num_frequencies" in names, (len(names), names)
    got = s.call("get_parameters", names=["num_frequencies", "dense.height"]).values
    assert [v.integer_value for v in got] == [4, 7], got
    ok = s.call("set_parameters", parameters=[T.Parameter(name="num_frequencies", value=pv_int(6))]).results
    assert [r.successful for r in ok] == [True], ok
    assert s.call("get_parameters", names=["num_frequencies"]).values[0].integer_value == 6
    bad = s.call("set_parameters", parameters=[T.Parameter(name="num_frequencies", value=pv_int(-3))]).results
    assert not bad[0].successful and bad[0].reason, bad
    qos = "qos_overrides./camera/camera_info.subscription.reliability"
    assert qos in names, [n for n in names if n.startswith("qos_overrides.")]
    asked = ["num_frequencies", "topics.image", "roi.scale", qos, "no.such"]
    d = s.call("describe_parameters", names=asked).descriptors
    assert [x.name for x in d] == asked, d
    nf, ti, rs, q, unknown = d
    assert (nf.type, nf.read_only, len(nf.integer_range)) == (2, False, 1), nf  # 2: integer
    assert (nf.integer_range[0].from_value, nf.integer_range[0].to_value) == (1, 16), nf
    assert nf.description and "1..16" in nf.additional_constraints, nf
    assert (ti.type, ti.read_only, ti.integer_range, ti.floating_point_range) == (4, True, [], []), ti  # 4: string
    assert rs.type == 3 and rs.floating_point_range and rs.floating_point_range[0].from_value == 0.05, rs
    assert q.read_only and q.type == 4 and q.description, q
    assert unknown.type == 0, unknown  # not set
    types = s.call("get_parameter_types", names=["num_frequencies", "topics.image", "roi.scale", "no.such"]).types
    assert list(types) == [2, 4, 3, 0], types  # integer, string, double, not set
    at = s.call("set_parameters_atomically", parameters=[T.Parameter(name="num_frequencies", value=pv_int(5)),
                                                         T.Parameter(name="num_frequencies", value=pv_int(-1))]).result
    assert not at.successful and at.reason, at  # one bad value: none applied
    assert s.call("get_parameters", names=["num_frequencies"]).values[0].integer_value == 6
    at = s.call("set_parameters_atomically", parameters=[T.Parameter(name="num_frequencies", value=pv_int(5))]).result
    assert at.successful, at
    assert s.call("get_parameters", names=["num_frequencies"]).values[0].integer_value == 5
    print(f"{layout}: {len(names)} names, get, set, describe, types, an atomic set and refused sets answered", flush=True)


if __name__ == "__main__":
    if len(sys.argv) != 3 or sys.argv[1] not in ("enhanced", "cyclone"):
        sys.exit(__doc__)
    main(sys.argv[1], int(sys.argv[2]))
