"""Calls kpe_node's parameter services as `ros2 param` does on each RMW, over the plain
rq/rr topics, from Cyclone DDS (PyPI). Run only inside a private network namespace.

usage: param_peer.py enhanced|cyclone N
  enhanced: requests as rmw_fastrtps_cpp writes them (identity in inline QoS);
  cyclone:  with rmw_cyclonedds_cpp's 16-byte header, which each reply must echo.
Checks: list_parameters gives N names, get_parameters the defaults, set_parameters takes a
valid runtime value (read back) and refuses an out-of-range one with a reason.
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
    print(f"{layout}: {len(names)} names, get, set and a refused set answered", flush=True)


if __name__ == "__main__":
    if len(sys.argv) != 3 or sys.argv[1] not in ("enhanced", "cyclone"):
        sys.exit(__doc__)
    main(sys.argv[1], int(sys.argv[2]))
