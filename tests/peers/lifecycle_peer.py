"""Drives `kpe_node run --lifecycle` as `ros2 lifecycle set` would, over the plain rq/rr
service topics, from Cyclone DDS (PyPI). Run only inside a private network namespace.

usage: lifecycle_peer.py enhanced|cyclone N
  enhanced: requests as rmw_fastrtps_cpp writes them (identity in inline QoS);
  cyclone:  with rmw_cyclonedds_cpp's 16-byte header, which the reply must echo.
Checks: the state after each step, the available transitions, a refused transition, the
diagnostics' lifecycle state, encodings (f64-checked) only while active, the transition
events in order; ends with `shutdown`, after which the node exits 0 by itself.
"""

import sys
import time

from cyclonedds.core import Policy, Qos
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

import dds_types as T
from dds_peer import KEEP_ALL, NODE, Peer, ask_until_answered, camera_info, check_frames, detections, stamp_of, valid, wait_until

SERVICE = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(10),
              Policy.DataRepresentation(use_cdrv0_representation=True))


# Per service a request that changes nothing: its answer shows the reply path works.
PROBES = {
    "get_state": {}, "get_available_states": {}, "get_available_transitions": {},
    "get_transition_graph": {},
    # activate from unconfigured: refused, and the node stays unconfigured.
    "change_state": {"transition": lambda: T.Transition(id=3, label="activate")},
    "list_parameters": {}, "get_parameters": {"names": ["num_frequencies"]},
    "describe_parameters": {"names": ["num_frequencies"]},
    "get_parameter_types": {"names": ["num_frequencies"]},
    # a parameter the node does not have: refused, nothing set.
    "set_parameters": {"parameters": lambda: [T.Parameter(name="no.such")]},
    "set_parameters_atomically": {"parameters": lambda: [T.Parameter(name="no.such")]},
}


class Services:
    """One writer and reader per service, kept for the whole run, as an rcl client is."""

    def __init__(self, dp, layout, types=None):
        self.header = layout == "cyclone"
        self.types = types or T.lifecycle_services(self.header)
        self.ends, self.seq = {}, 0
        for name, (req, resp) in self.types.items():
            w = DataWriter(dp, Topic(dp, f"rq/{NODE}/{name}Request", req), qos=SERVICE)
            r = DataReader(dp, Topic(dp, f"rr/{NODE}/{name}Reply", resp), qos=SERVICE)
            self.ends[name] = (w, r)
        for name, (w, r) in self.ends.items():
            wait_until(f"{name} server", lambda w=w, r=r: w.get_matched_subscriptions() and r.get_matched_publications())
        for name in self.ends:
            self.probe(name)

    def send(self, name, **fields):
        req_t, _ = self.types[name]
        self.seq += 1
        if self.header:
            fields.update(guid=[1, 2, 3, 4, 5, 6, 7, self.seq % 256], seq_high=0, seq_low=self.seq)
        self.ends[name][0].write(req_t(**fields))

    def probe(self, name, patience=2.0, timeout=60):
        """Sends the service's harmless request until one is answered. Our reader matching the
        node's reply writer does not mean that writer has matched our reader yet, and a reply
        written before then is lost to us; the first real call goes out once a probe came back."""
        r = self.ends[name][1]
        fields = {k: v() if callable(v) else v for k, v in PROBES[name].items()}
        got, sent = ask_until_answered(lambda: self.send(name, **fields), r.take, f"{name} (probe)", patience, timeout)
        # Answers to the earlier probes, if they come, are taken here, not by the calls that
        # follow (with the header layout those are told apart anyway).
        answered, late = len(got), time.monotonic() + patience
        while not self.header and answered < sent and time.monotonic() < late:
            answered += len(r.take())
            time.sleep(0.02)

    def call(self, name, **fields):
        r = self.ends[name][1]
        self.send(name, **fields)
        end = time.monotonic() + 10
        while time.monotonic() < end:
            for reply in r.take():
                if self.header:
                    # The echoed header says which request this answers: an earlier probe's
                    # answer is passed over.
                    if reply.seq_low < self.seq:
                        continue
                    assert list(reply.guid)[7] == self.seq % 256 and reply.seq_low == self.seq, reply
                return reply
            time.sleep(0.02)
        sys.exit(f"no reply from {name}")

    def state(self):
        return self.call("get_state").current_state.label

    def change(self, label, tid=0):
        return self.call("change_state", transition=T.Transition(id=tid, label=label)).success


def send_frames(p, first, n):
    infos, dets = {}, {}
    for i in range(first, first + n):
        s = stamp_of(i)
        key = (s.sec, s.nanosec)
        infos[key], dets[key] = camera_info(s), detections(s, i)
        p.info_w.write(infos[key])
        p.det_w.write(dets[key])
        time.sleep(0.02)
    return infos, dets


def nothing_arrives(enc_r, secs):
    end = time.monotonic() + secs
    while time.monotonic() < end:
        got = valid(enc_r.take(N=100))
        assert not got, f"{len(got)} encodings while not active"
        time.sleep(0.05)


def diag_lifecycle(diag_r, want, timeout=10):
    seen = []

    def found():
        for a in valid(diag_r.take(N=100)):
            for s in a.status:
                v = {kv.key: kv.value for kv in s.values}
                seen.append(v.get("lifecycle"))
                if v.get("lifecycle") == want:
                    return True
        return False
    wait_until(f"diagnostics saying {want} (saw {seen[-3:]})", found, timeout)


def main(layout, n):
    p = Peer()
    enc_r = p.reader("rt/kpe/encodings", T.RoiEncodingArray)
    diag_r = p.reader("rt/diagnostics", T.DiagnosticArray)
    ev_r = p.reader(f"rt/{NODE}/transition_event", T.TransitionEvent)
    svc = Services(p.dp, layout)

    assert svc.state() == "unconfigured"
    assert [t.transition.label for t in svc.call("get_available_transitions").available_transitions] == ["configure", "shutdown"]
    assert len(svc.call("get_transition_graph").available_transitions) == 25
    assert "errorprocessing" in [s.label for s in svc.call("get_available_states").available_states]
    diag_lifecycle(diag_r, "unconfigured")
    assert not svc.change("activate"), "activate from unconfigured must be refused"
    assert svc.state() == "unconfigured"
    assert p.info_w.get_matched_subscriptions() == [], "inputs open before configure"

    assert svc.change("configure", 1) and svc.state() == "inactive"
    p.wait_matched(enc_r)
    send_frames(p, 0, n)
    nothing_arrives(enc_r, 1.5)
    diag_lifecycle(diag_r, "inactive")

    assert svc.change("activate", 3) and svc.state() == "active"
    infos, dets = send_frames(p, 100, n)
    checked = check_frames(enc_r, infos, dets, n, 4)
    diag_lifecycle(diag_r, "active")

    assert svc.change("deactivate", 4) and svc.state() == "inactive"
    send_frames(p, 200, n)
    nothing_arrives(enc_r, 1.5)
    assert svc.change("cleanup") and svc.state() == "unconfigured"
    wait_until("inputs closed at cleanup", lambda: p.info_w.get_matched_subscriptions() == [], 10)

    # `ros2 service call .../change_state` style: label only, id 0.
    assert svc.change("shutdown")
    events = []
    # Samples with data only (`valid` looks for a header, which events lack).
    take = lambda: [e for e in ev_r.take(N=100) if hasattr(e, "transition")]
    wait_until("ten transition events", lambda: events.extend(take()) or len(events) >= 10, 10)
    path = [(e.start_state.label, e.transition.label, e.goal_state.label) for e in events]
    ok, fail = "transition_success", "transition_failure"
    assert path == [
        ("unconfigured", "configure", "configuring"), ("configuring", ok, "inactive"),
        ("inactive", "activate", "activating"), ("activating", ok, "active"),
        ("active", "deactivate", "deactivating"), ("deactivating", ok, "inactive"),
        ("inactive", "cleanup", "cleaningup"), ("cleaningup", ok, "unconfigured"),
        ("unconfigured", "shutdown", "shuttingdown"), ("shuttingdown", ok, "finalized"),
    ], path
    assert fail not in [t for _, t, _ in path]
    print(f"lifecycle {layout}: {n} frames encoded only while active ({checked} ROIs against f64), "
          f"{len(events)} transition events, activate refused while unconfigured", flush=True)


if __name__ == "__main__":
    if len(sys.argv) != 3 or sys.argv[1] not in ("enhanced", "cyclone"):
        sys.exit(__doc__)
    main(sys.argv[1], int(sys.argv[2]))
