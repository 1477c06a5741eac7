"""Service calls for the Fast DDS peer (fastdds_peer.cpp `services`), and the check of the
replies. The peer sends each request as rmw_fastrtps_cpp does: a plain request on
rq/<node>/<service>Request whose related sample identity names the client's reply reader,
and takes the reply on rr/<node>/<service>Reply whose related sample identity must be the
request's own identity (writer GUID and sequence number). Serialization only here (Cyclone
DDS's Python types, XCDR1 as ROS 2 sends); no DDS traffic from this process.

  make params|lifecycle FILE   the requests: per service a harmless probe ('p', sent until
                               one is answered, so that the node's reply writer has matched
                               the peer's reader), then the calls ('r') in order
  check params|lifecycle FILE  the replies the peer wrote, one per call, each with the
                               peer's verdict on its identity

Requests record: kind, u8 + service name, u8 + request type, u8 + reply type, u32 LE + CDR.
Replies record: u8 identity ok (1) or wrong (0), u32 LE + reply CDR.
"""
import struct
import sys

import dds_types as T
from dds_peer import pv_int

PARAM = lambda name, v: T.Parameter(name=name, value=pv_int(v))


def params_calls():
    """(service, probe fields, [(call fields, check of the reply)])."""
    s = T.parameter_services(False)
    nf = lambda want: lambda r: [v.integer_value for v in r.values] == [want]
    return s, [
        ("list_parameters", {}, [({}, lambda r: "num_frequencies" in r.result.names and "topics.output" in r.result.names)]),
        ("get_parameters", {"names": []}, [({"names": ["num_frequencies", "dense.height"]},
                                            lambda r: [v.integer_value for v in r.values] == [4, 7])]),
        ("describe_parameters", {"names": []}, [({"names": ["num_frequencies", "topics.image"]},
                                                 lambda r: [(d.name, d.type, d.read_only) for d in r.descriptors]
                                                 == [("num_frequencies", 2, False), ("topics.image", 4, True)])]),
        ("get_parameter_types", {"names": []}, [({"names": ["num_frequencies", "roi.scale", "no.such"]},
                                                 lambda r: list(r.types) == [2, 3, 0])]),
        ("set_parameters", {"parameters": []}, [
            ({"parameters": [PARAM("num_frequencies", 6)]}, lambda r: [x.successful for x in r.results] == [True]),
            ({"parameters": [PARAM("num_frequencies", -3)]}, lambda r: not r.results[0].successful and r.results[0].reason),
        ]),
        ("set_parameters_atomically", {"parameters": []}, [
            ({"parameters": [PARAM("num_frequencies", 5), PARAM("num_frequencies", -1)]},
             lambda r: not r.result.successful and r.result.reason),
            ({"parameters": [PARAM("num_frequencies", 5)]}, lambda r: r.result.successful),
        ]),
        ("get_parameters", None, [({"names": ["num_frequencies"]}, nf(5))]),
    ]


def lifecycle_calls():
    s = T.lifecycle_services(False)
    label = lambda want: lambda r: r.current_state.label == want
    change = lambda lab, tid=0: {"transition": T.Transition(id=tid, label=lab)}
    return s, [
        ("get_state", {}, [({}, label("unconfigured"))]),
        ("get_available_states", {}, [({}, lambda r: "errorprocessing" in [x.label for x in r.available_states])]),
        ("get_available_transitions", {}, [({}, lambda r: [t.transition.label for t in r.available_transitions] == ["configure", "shutdown"])]),
        ("get_transition_graph", {}, [({}, lambda r: len(r.available_transitions) == 25)]),
        # The probe: a transition refused from unconfigured, which changes nothing.
        ("change_state", change("activate"), [
            (change("activate"), lambda r: not r.success),
            (change("configure", 1), lambda r: r.success),
        ]),
        ("get_state", None, [({}, label("inactive"))]),
        ("change_state", None, [(change("activate", 3), lambda r: r.success)]),
        ("get_state", None, [({}, label("active"))]),
    ]


def calls(which):
    return params_calls() if which == "params" else lifecycle_calls()


def text(s):
    b = s.encode()
    return struct.pack("<B", len(b)) + b


def make(which, path):
    types, plan = calls(which)
    with open(path, "wb") as f:
        for service, probe, real in plan:
            req, resp = types[service]
            head = text(service) + text(req.__idl_typename__) + text(resp.__idl_typename__)
            for kind, fields in ([(b"p", probe)] if probe is not None else []) + [(b"r", c) for c, _ in real]:
                cdr = req(**fields).serialize(use_version_2=False)
                f.write(kind + head + struct.pack("<I", len(cdr)) + cdr)


def check(which, path):
    types, plan = calls(which)
    with open(path, "rb") as f:
        data = f.read()
    at, n = 0, 0
    for service, _, real in plan:
        _, resp = types[service]
        for _, ok in real:
            assert at < len(data), f"no reply to call {n + 1} ({service})"
            good, size = struct.unpack_from("<BI", data, at)
            reply = resp.deserialize(data[at + 5:at + 5 + size])
            at += 5 + size
            n += 1
            assert good == 1, f"{service}: the reply's related sample identity is not the request's"
            assert ok(reply), (service, reply)
    assert at == len(data), "more replies than calls"
    names = sorted({s for s, _, _ in plan})
    print(f"fastdds {which}: {n} calls to {len(names)} services ({', '.join(names)}), "
          f"each reply's related sample identity the request's, each reply checked", flush=True)


if __name__ == "__main__":
    if len(sys.argv) != 4 or sys.argv[1] not in ("make", "check") or sys.argv[2] not in ("params", "lifecycle"):
        sys.exit(__doc__)
    (make if sys.argv[1] == "make" else check)(sys.argv[2], sys.argv[3])
