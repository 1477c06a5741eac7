"""A ROS 2 peer on rmw_zenoh's protocol that kpe_node did not write: eclipse-zenoh for the
session, zenoh-ros2-sdk (PyPI) for rmw_zenoh's key expressions, liveliness tokens,
attachments, name mangling, QoS strings and RIHS01 hashes, and Cyclone DDS's Python IDL
types for CDR (no DDS participant is made: nothing goes over DDS).

usage: zenoh_peer.py router LISTEN [CONNECT]      a Zenoh router until SIGTERM
       zenoh_peer.py frames ROUTER DEFS N [SUBS]  camera info + detections in, N encodings out,
                                                  each checked in f64; the graph; parameter calls;
                                                  SUBS: the sessions subscribed to the inputs (1)
       zenoh_peer.py bad ROUTER DEFS               a sample without attachment, one with a wrong
                                                  hash, a truncated one; then a good frame
       zenoh_peer.py lifecycle ROUTER DEFS         configure + activate over Zenoh, then frames
       zenoh_peer.py outage ROUTER DEFS MARKS      frames at 30 Hz until the file MARKS says
                                                  "stop"; gaps and resume times to stdout
       zenoh_peer.py listen ROUTER DEFS N READY    N encodings (a replay's), once and in order;
                                                  touches READY once subscribed
ROUTER: the endpoint to connect to (tcp/127.0.0.1:7448). DEFS: JSON
{type: {pkg/msg/Type: definition}} and {"services": {...}} as type_hash_peer.py reads, and
"jazzy_hashes": {type: hash} for what zenoh-ros2-sdk cannot hash (bounded sequences).
"""

import json
import os
import signal
import struct
import sys
import threading
import time

import zenoh
from zenoh_ros2_sdk.attachment import Attachment
from zenoh_ros2_sdk.entity import EndpointEntity, EntityKind, NodeEntity
from zenoh_ros2_sdk.keyexpr import endpoint_liveliness_keyexpr, node_liveliness_keyexpr, topic_keyexpr
from zenoh_ros2_sdk.qos import QosProfile
from zenoh_ros2_sdk.utils import compute_service_type_hash, compute_type_hash_from_msg, ros2_to_dds_type

sys.path.insert(0, os.path.dirname(__file__))
import dds_types as T  # noqa: E402
from dds_peer import camera_info, check_message, detections, mostly_checked, stamp_of  # noqa: E402

DOMAIN = 0
NODE = "/kpe_encoder"
L = 4
# Reconnect to a lost router within a second.
RETRY = "{period_init_ms: 250, period_max_ms: 1000, period_increase_factor: 2}"


def router(listen, connect=None):
    c = zenoh.Config()
    c.insert_json5("mode", '"router"')
    c.insert_json5("listen/endpoints", json.dumps([listen]))
    c.insert_json5("scouting/multicast/enabled", "false")
    c.insert_json5("connect/endpoints", json.dumps([connect] if connect else []))
    c.insert_json5("connect/retry", RETRY)
    s = zenoh.open(c)
    done = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: done.set())
    signal.signal(signal.SIGINT, lambda *_: done.set())
    print(f"router {s.info.zid()} on {listen}", flush=True)
    done.wait()
    s.close()


class Peer:
    """One Zenoh session with a node's liveliness token, as rmw_zenoh declares them."""

    def __init__(self, endpoint, defs_path):
        with open(defs_path) as f:
            self.defs = json.load(f)
        c = zenoh.Config()
        c.insert_json5("mode", '"peer"')
        c.insert_json5("connect/endpoints", json.dumps([endpoint]))
        c.insert_json5("listen/endpoints", '["tcp/127.0.0.1:0"]')
        c.insert_json5("scouting/multicast/enabled", "false")
        c.insert_json5("connect/retry", RETRY)
        self.s = zenoh.open(c)
        self.zid = str(self.s.info.zid())
        self.node = NodeEntity(domain_id=DOMAIN, session_id=self.zid, node_id=0, node_name="zenoh_peer", namespace="/")
        self.tokens = [self.s.liveliness().declare_token(node_liveliness_keyexpr(self.node))]
        self.next_id = 1

    def hash(self, ty):
        # Jazzy's published hash where the SDK cannot compute it (bounded sequences).
        if ty in self.defs.get("jazzy_hashes", {}):
            return self.defs["jazzy_hashes"][ty]
        if "/srv/" in ty:
            sv = self.defs["services"][ty]
            return compute_service_type_hash(ty, sv["request"] or "# (empty)\n", sv["response"], sv["deps"])
        texts = self.defs["messages"][ty]
        return compute_type_hash_from_msg(ty, texts[ty], {k: v for k, v in texts.items() if k != ty})

    def entity(self, kind, name, ty):
        eid, self.next_id = self.next_id, self.next_id + 1
        ep = EndpointEntity(node=self.node, entity_id=eid, kind=kind, name=name,
                            dds_type_name=ros2_to_dds_type(ty), type_hash=self.hash(ty),
                            qos=QosProfile().encode())
        self.tokens.append(self.s.liveliness().declare_token(endpoint_liveliness_keyexpr(ep)))
        return topic_keyexpr(DOMAIN, name, ros2_to_dds_type(ty), self.hash(ty)), eid

    def publisher(self, topic, ty):
        key, eid = self.entity(EntityKind.PUBLISHER, topic, ty)
        return Pub(self.s.declare_publisher(key), eid)

    def subscribe(self, topic, ty, cls):
        got = []
        lock = threading.Lock()
        key, _ = self.entity(EntityKind.SUBSCRIPTION, topic, ty)

        def on(sample):
            att = sample.attachment
            assert att is not None, f"a sample on {topic} without rmw_zenoh's attachment"
            a = att.to_bytes()
            seq, ts, n = struct.unpack_from("<qqB", a)
            assert n == 16 and len(a) == 33, a
            with lock:
                got.append((seq, cls.deserialize(sample.payload.to_bytes())))
        self.tokens.append(self.s.declare_subscriber(key, on))
        return got

    def graph(self):
        """Every liveliness token in the domain, as rmw_zenoh's graph cache reads them."""
        return [str(r.ok.key_expr) for r in self.s.liveliness().get(f"@ros2_lv/{DOMAIN}/**", timeout=3) if r.ok]

    def wait_node(self, subs, timeout=30, count=1):
        """Waits until `count` subscriptions of other sessions to each of `subs` are in the graph."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            keys = [k.split("/") for k in self.graph()]
            theirs = [k for k in keys if len(k) > 9 and k[5] == "MS" and k[2] != self.zid]
            if all(sum(k[9] == t.replace("/", "%") for k in theirs) >= count for t in subs):
                return ["/".join(k) for k in keys]
            time.sleep(0.1)
        sys.exit(f"timed out waiting for the node's subscriptions ({self.graph()})")

    def call(self, service, ty, request, response_cls, seq):
        key, eid = self.entity(EntityKind.CLIENT, f"{NODE}/{service}", ty)
        gid = bytes([eid] * 16)
        att = Attachment(sequence_id=seq, timestamp_ns=time.time_ns(), gid=gid).to_bytes()
        for _ in range(50):
            replies = list(self.s.get(key, payload=request.serialize(), attachment=att, timeout=2))
            for r in replies:
                if r.ok:
                    return response_cls.deserialize(r.ok.payload.to_bytes())
            time.sleep(0.1)
        sys.exit(f"no reply from {service}")


class Pub:
    def __init__(self, pub, eid):
        self.pub, self.seq, self.gid = pub, 0, bytes([0xA0 + eid] * 16)

    def put(self, msg, attach=True, raw=None):
        self.seq += 1
        att = Attachment(sequence_id=self.seq, timestamp_ns=time.time_ns(), gid=self.gid).to_bytes()
        data = raw if raw is not None else msg.serialize()
        if attach:
            self.pub.put(data, attachment=att)
        else:
            self.pub.put(data)


def open_io(p, subscribers=1):
    info = p.publisher("/camera/camera_info", "sensor_msgs/msg/CameraInfo")
    det = p.publisher("/detections", "vision_msgs/msg/Detection2DArray")
    enc = p.subscribe("/kpe/encodings", "kpe_msgs/msg/RoiEncodingArray", T.RoiEncodingArray)
    diag = p.subscribe("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", T.DiagnosticArray)
    topics = ["/camera/camera_info", "/detections"]
    keys = p.wait_node(topics, count=subscribers)
    if subscribers > 1:  # a recorder too: it subscribes to the output as well
        p.wait_node(["/kpe/encodings"])
    return info, det, enc, diag, keys


def send(info, det, i):
    s = stamp_of(i)
    ci, d = camera_info(s), detections(s, i)
    info.put(ci)
    det.put(d)
    return (s.sec, s.nanosec), ci, d


def wait_for(what, cond, timeout=30):
    end = time.monotonic() + timeout
    while not cond():
        if time.monotonic() > end:
            sys.exit(f"timed out waiting for {what}")
        time.sleep(0.02)


def check_in_order(enc, sent):
    """Every encoding once, in the order sent, each one's ROIs checked in f64."""
    stamps = [(m.header.stamp.sec, m.header.stamp.nanosec) for _, m in enc]
    assert stamps == [k for k, _, _ in sent], (len(stamps), len(sent))
    seqs = [s for s, _ in enc]
    assert seqs == sorted(set(seqs)), "attachment sequence numbers repeat or go back"
    return mostly_checked(sum(check_message(m, ci, d, L) for (_, m), (_, ci, d) in zip(enc, sent)), [m for _, m in enc])


def check_graph(p, keys):
    """The node, its publishers and subscriptions, with types and the peer's own hashes."""
    mine = [k.split("/") for k in keys if k.split("/")[8:9] == ["kpe_encoder"]]
    kinds = {(k[5], k[9].replace("%", "/"), k[10], k[11]) for k in mine if len(k) >= 12}
    want = [("MS", "/camera/camera_info", "sensor_msgs/msg/CameraInfo"),
            ("MS", "/detections", "vision_msgs/msg/Detection2DArray"),
            ("MP", "/kpe/encodings", "kpe_msgs/msg/RoiEncodingArray"),
            ("MP", "/diagnostics", "diagnostic_msgs/msg/DiagnosticArray"),
            ("SS", "/kpe_encoder/list_parameters", "rcl_interfaces/srv/ListParameters")]
    for kind, name, ty in want:
        entry = (kind, name, ros2_to_dds_type(ty), p.hash(ty))
        assert entry in kinds, (entry, sorted(kinds))
    assert any(k[5] == "NN" for k in mine), "no node token for /kpe_encoder"
    return len(kinds)


def diag_value(diag, key):
    for _, m in reversed(list(diag)):
        for st in m.status:
            for v in st.values:
                if v.key == key:
                    return v.value
    return None


def frames(endpoint, defs, n, subscribers=1):
    p = Peer(endpoint, defs)
    info, det, enc, diag, keys = open_io(p, subscribers)
    print(f"graph: {check_graph(p, keys)} endpoints of /kpe_encoder with the peer's hashes", flush=True)
    req = T.ListParametersRequest(prefixes=[], depth=0)
    names = p.call("list_parameters", "rcl_interfaces/srv/ListParameters", req, T.ListParametersResponse, 1).result.names
    assert "num_frequencies" in names and "topics.output" in names, names
    print(f"list_parameters: {len(names)} names", flush=True)
    dq, dr = T.parameter_services(False)["describe_parameters"]
    d = p.call("describe_parameters", "rcl_interfaces/srv/DescribeParameters", dq(names=["num_frequencies"]), dr, 2).descriptors[0]
    assert d.description and d.integer_range and d.integer_range[0].from_value >= 1, d
    print(f"describe_parameters: num_frequencies in [{d.integer_range[0].from_value}, {d.integer_range[0].to_value}]", flush=True)
    sent = []
    for i in range(n):
        sent.append(send(info, det, i))
        time.sleep(1 / 30)
    wait_for(f"{n} encodings", lambda: len(enc) >= n)
    time.sleep(0.5)  # a duplicate would have come by now
    rois = check_in_order(list(enc), sent)
    size = sum(len(m.serialize()) for _, m in enc) / len(enc)
    print(f"encodings: {size:.0f} bytes per frame of 20 boxes (sparse, L = {L})", flush=True)
    wait_for("diagnostics counting the inputs", lambda: diag_value(diag, "detections received") == str(n), 10)
    print(f"frames: {n} encodings once and in order, {rois} rois checked in f64; node counted {n} detections", flush=True)


def bad(endpoint, defs):
    p = Peer(endpoint, defs)
    info, det, enc, diag, _ = open_io(p)
    wrong = p.s.declare_publisher(topic_keyexpr(DOMAIN, "/detections", ros2_to_dds_type("vision_msgs/msg/Detection2DArray"),
                                                "RIHS01_" + "ab" * 32))
    s = stamp_of(0)
    d = detections(s, 0)
    det.put(d, attach=False)  # no attachment
    wrong.put(d.serialize(), attachment=Attachment(sequence_id=1, timestamp_ns=time.time_ns(), gid=b"\x01" * 16).to_bytes())
    det.put(None, raw=d.serialize()[:40])  # truncated CDR
    time.sleep(0.3)
    sent = [send(info, det, 1)]
    wait_for("the good frame's encoding", lambda: len(enc) >= 1)
    rois = check_in_order(list(enc), sent)
    wait_for("3 undecodable inputs in diagnostics", lambda: diag_value(diag, "undecodable inputs") == "3", 10)
    print(f"bad: 3 bad samples counted and dropped, the next frame encoded ({rois} rois checked)", flush=True)


def lifecycle(endpoint, defs):
    p = Peer(endpoint, defs)
    svc = T.lifecycle_services(False)
    ty = "lifecycle_msgs/srv/"
    get_q, get_r = svc["get_state"]
    chg_q, chg_r = svc["change_state"]
    assert p.call("get_state", ty + "GetState", get_q(), get_r, 1).current_state.id == 1
    for seq, (tid, label, state) in enumerate([(1, "configure", 2), (3, "activate", 3)], start=2):
        assert p.call("change_state", ty + "ChangeState", chg_q(transition=T.Transition(id=tid, label=label)), chg_r, seq).success
        assert p.call("get_state", ty + "GetState", get_q(), get_r, 10 + seq).current_state.id == state
    info, det, enc, _, _ = open_io(p)
    sent = []
    for i in range(5):
        sent.append(send(info, det, i))
        time.sleep(1 / 30)
    wait_for("5 encodings", lambda: len(enc) >= 5)
    print(f"lifecycle: configured and activated over Zenoh; {check_in_order(list(enc), sent)} rois checked", flush=True)


def outage(endpoint, defs, marks):
    """Frames at 30 Hz; the script stops router A for 5 s and writes "up <t>" to MARKS when it
    is back, and "stop" at the end. Prints the gap, the resume delay, and what was lost."""
    p = Peer(endpoint, defs)
    info, det, enc, _, _ = open_io(p)
    arrivals, i, up = {}, 0, None
    while True:
        text = open(marks).read() if os.path.exists(marks) else ""
        if "stop" in text:
            break
        if up is None and text.startswith("up "):
            up = float(text.split()[1])
        send(info, det, i)
        i += 1
        for _, m in list(enc)[len(arrivals):]:
            arrivals[len(arrivals)] = (time.time(), (m.header.stamp.sec, m.header.stamp.nanosec))
        time.sleep(1 / 30)
    time.sleep(1)
    for _, m in list(enc)[len(arrivals):]:
        arrivals[len(arrivals)] = (time.time(), (m.header.stamp.sec, m.header.stamp.nanosec))
    assert up is not None, "the script never said the router was back"
    after = [t for t, _ in arrivals.values() if t >= up]
    assert after, "no encoding after the router came back"
    stamps = [s for _, s in arrivals.values()]
    assert stamps == sorted(set(stamps)), "encodings repeated or out of order"
    print(f"outage: sent {i}, received {len(stamps)}, lost {i - len(stamps)}; "
          f"resumed {after[0] - up:.2f} s after the router came back", flush=True)


def listen(endpoint, defs, n, ready):
    p = Peer(endpoint, defs)
    enc = p.subscribe("/kpe/encodings", "kpe_msgs/msg/RoiEncodingArray", T.RoiEncodingArray)
    open(ready, "w").close()
    wait_for(f"{n} encodings", lambda: len(enc) >= n, 60)
    time.sleep(0.5)
    stamps = [(m.header.stamp.sec, m.header.stamp.nanosec) for _, m in enc]
    assert len(stamps) == n and stamps == sorted(set(stamps)), stamps
    print(f"listen: {n} encodings once and in order", flush=True)


if __name__ == "__main__":
    a = sys.argv[1:]
    if a[:1] == ["router"] and len(a) in (2, 3):
        router(*a[1:])
    elif a[:1] == ["frames"] and len(a) in (4, 5):
        frames(a[1], a[2], int(a[3]), int(a[4]) if len(a) == 5 else 1)
    elif a[:1] == ["bad"] and len(a) == 3:
        bad(a[1], a[2])
    elif a[:1] == ["lifecycle"] and len(a) == 3:
        lifecycle(a[1], a[2])
    elif a[:1] == ["outage"] and len(a) == 4:
        outage(a[1], a[2], a[3])
    elif a[:1] == ["listen"] and len(a) == 5:
        listen(a[1], a[2], int(a[3]), a[4])
    else:
        sys.exit(__doc__)
