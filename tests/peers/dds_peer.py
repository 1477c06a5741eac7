"""A ROS 2 peer over Cyclone DDS (cyclonedds from PyPI; types in dds_types.py), for kpe_node's
node tests. Run only inside a private network namespace (see tests/ros2_node.rs).

usage:
  dds_peer.py check N          parameters over the services, then N frames checked against f64,
                               then the diagnostics
  dds_peer.py publish N RATE [--from I]   publish N frames (camera info + detections) at
                               RATE Hz, stamps from frame I on; print "sent N"
  dds_peer.py latency N TOPIC  N detections one at a time; round trip to TOPIC (p50/p99 in us)
  dds_peer.py simtime SECS     /clock at 10x wall time into a use_sim_time node; diagnostics follow
  dds_peer.py clock SECS LOG DONE  receive /clock until LOG's last log time or the replay's end
                               (the file DONE exists), print its count and rate
  dds_peer.py listen E D SECS [--frames N | --inputs]   count encodings and detections until E
                               and D arrived or SECS passed; check the encodings in f64 against
                               `publish`'s first N frames, or against the inputs that came with
                               them (a replay with --publish-inputs)
  dds_peer.py diag KEY SECS    print "KEY=value" from the first diagnostics holding KEY
  dds_peer.py publish_and_listen N RATE SECS OUTAGE_FILE   both, on one participant
  dds_peer.py load TOPIC BOXES RATE SECS   BOXES-box detections at RATE Hz for SECS s; replies
                               on TOPIC counted and timed ("load ... sent S got G p50 P p99 Q")
"""

import json
import math
import os
import sys
import threading
import time

from cyclonedds.core import Listener, Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

import dds_types as T
from ros_defs import Camera, box_of, sinusoids

TOL = 2e-6
NODE = "kpe_encoder"
RELIABLE = Qos(
    Policy.Reliability.Reliable(duration(seconds=1)),
    Policy.History.KeepLast(100),
    Policy.DataRepresentation(use_cdrv0_representation=True),
)
KEEP_ALL = Qos(
    Policy.Reliability.Reliable(duration(seconds=1)),
    Policy.History.KeepAll,
    Policy.DataRepresentation(use_cdrv0_representation=True),
)
SERVICE = Qos(
    Policy.Reliability.Reliable(duration(seconds=1)),
    Policy.History.KeepLast(1),
    Policy.DataRepresentation(use_cdrv0_representation=True),
)


def camera_info(stamp):
    fx, cx, cy = 721.5377, 609.5593, 172.854
    return T.CameraInfo(
        header=T.Header(stamp=stamp, frame_id="cam0"), height=375, width=1242,
        distortion_model="plumb_bob", d=[-0.3691481, 0.1968681, 0.001353473, 0.0005677587, -0.06770705],
        k=[fx, 0, cx, 0, fx, cy, 0, 0, 1], r=[1.0, 0, 0, 0, 1, 0, 0, 0, 1],
        p=[fx, 0, cx, 0, 0, fx, cy, 0, 0, 0, 1, 0],
    )


# KPE_MARKER: a frame id the detections carry instead of "cam0", for the sniffer to look for
# in a secured run's datagrams (tests/scripts/secure_cyclone.sh).
FRAME_ID = os.environ.get("KPE_MARKER", "cam0")


def detections(stamp, i, n=20):
    dets = []
    for b in range(n):
        k = i * 7 + b * 13
        det = T.Detection2D(header=T.Header(stamp=stamp, frame_id=FRAME_ID), id=f"d{b}")
        det.bbox.center.position.x = 40.0 + (k * 37.0) % 1160.0
        det.bbox.center.position.y = 30.0 + (k * 23.0) % 320.0
        det.bbox.size_x = 10.0 + (k * 3.0) % 60.0
        det.bbox.size_y = 8.0 + (k * 5.0) % 50.0
        dets.append(det)
    return T.Detection2DArray(header=T.Header(stamp=stamp, frame_id=FRAME_ID), detections=dets)


def stamp_of(i):
    t = i * 33_333_333 if i > 10**9 else 1_750_000_000 * 10**9 + i * 33_333_333
    return T.Time(sec=t // 10**9, nanosec=t % 10**9)


def wait_until(what, cond, timeout=30.0, state=None):
    """Polls `cond` until it holds; after `timeout` s exits, saying `state()` if given."""
    end = time.monotonic() + timeout
    while not cond():
        if time.monotonic() > end:
            sys.exit(f"timed out waiting for {what}" + (f" ({state()})" if state else ""))
        time.sleep(0.02)


def acknowledged(writer, secs):
    """Whether every matched reader acknowledged `writer`'s samples within `secs`. (Cyclone
    11's binding raises AttributeError on the timeout path of wait_for_acks.)"""
    try:
        return bool(writer.wait_for_acks(duration(seconds=secs)))
    except Exception:  # noqa: BLE001 - the binding's own bug, or a real failure: not acked
        return False


def peer_version():
    """The Cyclone DDS this peer runs on: the Python binding's version, and for a binding
    on Debian's library, that package's version."""
    from importlib.metadata import version
    v = version("cyclonedds")
    if v.startswith("0.10"):
        v += " on Debian's libddsc0debian (ROS 2 Humble's)"
    return v


class MatchCount(Listener):
    """Counts the remotes an endpoint has matched, from the matched-status callbacks.
    Cyclone 0.10's Python binding has no get_matched_* query; its listeners do report
    matches (for a secured peer: once the handshake has finished)."""

    def __init__(self):
        super().__init__()
        self.n = 0

    def on_publication_matched(self, writer, status):
        self.n = status.current_count

    def on_subscription_matched(self, reader, status):
        self.n = status.current_count


COUNTS = {}


def endpoint(cls, query, dp, topic, typ, qos):
    """A `cls` (DataWriter or DataReader) on `topic`; where the binding has no `query` for
    its matches (Cyclone 0.10), with a MatchCount listener that `has_match` reads."""
    if hasattr(cls, query):
        return cls(dp, Topic(dp, topic, typ), qos=qos)
    count = MatchCount()
    e = cls(dp, Topic(dp, topic, typ), qos=qos, listener=count)
    COUNTS[id(e)] = count
    return e


def writer(dp, topic, typ, qos):
    return endpoint(DataWriter, "get_matched_subscriptions", dp, topic, typ, qos)


def reader(dp, topic, typ, qos):
    return endpoint(DataReader, "get_matched_publications", dp, topic, typ, qos)


def has_match(entity, what):
    """The remotes `entity` matched (`what`: "subscriptions" or "publications"), as a list
    (the query) or a count (MatchCount, for entities made by writer() or reader()). Other
    entities on Cyclone 0.10: the first call waits 5 s and reports a match."""
    query = getattr(entity, f"get_matched_{what}", None)
    if query is not None:
        return query()
    if id(entity) in COUNTS:
        return COUNTS[id(entity)].n
    if id(entity) not in WAITED:
        time.sleep(5)
        WAITED.add(id(entity))
    return True


WAITED = set()


class Peer:
    def __init__(self):
        self.dp = DomainParticipant()
        self.info_w = writer(self.dp, "rt/camera/camera_info", T.CameraInfo, RELIABLE)
        self.det_w = writer(self.dp, "rt/detections", T.Detection2DArray, RELIABLE)

    def reader(self, topic, typ, qos=KEEP_ALL):
        return reader(self.dp, topic, typ, qos)

    def wait_matched(self, *readers):
        # KPE_PEER_READERS: how many subscriptions each input writer must have matched. A
        # listener also subscribes to the inputs, and matching it alone is no proof that
        # the node's readers are matched: frames written before that are, for a volatile
        # writer, not owed to the node (found under loss, where discovery is slow).
        k = int(os.environ.get("KPE_PEER_READERS", "1"))

        def enough(w):
            m = has_match(w, "subscriptions")
            return len(m) >= k if isinstance(m, list) else m is True or m >= k
        def matched():
            # Which subscriptions did match, for the message when too few did.
            def of(w):
                m = has_match(w, "subscriptions")
                if not isinstance(m, list):
                    return m
                data = getattr(w, "get_matched_subscription_data", lambda h: None)
                return [str(getattr(data(h), "participant_key", h)) for h in m]
            return f"camera_info matched {of(self.info_w)}, detections matched {of(self.det_w)}, wanted {k} each"
        wait_until("kpe_node's subscriptions", lambda: enough(self.info_w) and enough(self.det_w), 120, matched)
        for r in readers:
            wait_until("kpe_node's publishers", lambda r=r: has_match(r, "publications"))

    def call(self, service, req_type, resp_type, request, timeout=10.0, patience=2.0):
        """One call of an idempotent request (a get, or a set of the same values), sent again
        every `patience` s until answered: our reader matching the node's reply writer does
        not mean that writer has matched our reader yet, and a reply written before then is
        lost to us. The endpoints are this call's, so a late second answer goes with them."""
        return self.call_counted(service, req_type, resp_type, request, timeout, patience)[0]

    def call_counted(self, service, req_type, resp_type, request, timeout=10.0, patience=2.0):
        """As `call`: the reply, and how many times the request went out (the node may have
        served each of them, its reply to the earlier ones lost)."""
        w = DataWriter(self.dp, Topic(self.dp, f"rq/{NODE}/{service}Request", req_type), qos=SERVICE)
        r = DataReader(self.dp, Topic(self.dp, f"rr/{NODE}/{service}Reply", resp_type), qos=SERVICE)
        wait_until(f"{service} server", lambda: w.get_matched_subscriptions() and r.get_matched_publications())
        got, sent = ask_until_answered(lambda: w.write(request), r.take, service, patience, timeout)
        return got[0], sent


def ask_until_answered(send, take, what, patience=2.0, timeout=10.0):
    """`send()` again every `patience` s until `take()` gives replies: those replies and how
    many requests went out (a reply written before the node's reply writer matched our
    reader is lost to us, so the request is sent again)."""
    end, sent = time.monotonic() + timeout, 0
    while time.monotonic() < end:
        send()
        sent += 1
        due = min(end, time.monotonic() + patience)
        while time.monotonic() < due:
            got = take()
            if got:
                return got, sent
            time.sleep(0.02)
    sys.exit(f"no reply from {what} in {timeout:.0f} s")


def valid(samples):
    """Data samples only: a writer that leaves sends invalid (state-only) samples."""
    return [m for m in samples if hasattr(m, "header")]


def pv_int(v):
    return T.ParameterValue(type=2, integer_value=v)


def pv(v):
    """A ParameterValue of a JSON scalar, typed as rcl_interfaces does."""
    if isinstance(v, bool):
        return T.ParameterValue(type=1, bool_value=v)
    if isinstance(v, int):
        return T.ParameterValue(type=2, integer_value=v)
    if isinstance(v, float):
        return T.ParameterValue(type=3, double_value=v)
    return T.ParameterValue(type=4, string_value=v)


def check_parameter_table(p, names, path):
    """The node's services against kpe_node's parameter table (written by the Rust test):
    every parameter listed, and a change to each start-up one refused."""
    with open(path) as f:
        table = json.load(f)
    assert sorted(names) == sorted(table["names"]), (sorted(names), sorted(table["names"]))
    for probe in table["start_up"]:
        res = p.call("set_parameters", T.SetParametersRequest, T.SetParametersResponse,
                     T.SetParametersRequest(parameters=[T.Parameter(name=probe["name"], value=pv(probe["value"]))])).results[0]
        assert not res.successful and "start-up" in res.reason, (probe, res)
    print(f"parameter table: {len(names)} names, {len(table['start_up'])} start-up refusals", flush=True)


def check_message(m, info, det, L):
    """One RoiEncodingArray against an f64 evaluation of its frame; the ROIs compared."""
    cam = Camera(info)
    assert (m.fx, m.fy, m.cx, m.cy) == (cam.fx, cam.fy, cam.cx, cam.cy)
    assert m.num_frequencies == L and m.encoding == "kpe"
    want = [(i, d, box_of(d, cam.w, cam.h)) for i, d in enumerate(det.detections)]
    want = [(i, d, b) for i, d, b in want if b is not None]
    assert len(want) > 0 and len(m.rois) == len(want), (len(m.rois), len(want))
    checked = 0
    for roi, (i, d, (x0, y0, x1, y1, clipped)) in zip(m.rois, want):
        assert roi.id == d.id and (roi.x_min, roi.y_min, roi.x_max, roi.y_max) == (x0, y0, x1, y1)
        pts = [((x0 + x1) / 2, (y0 + y1) / 2), (x0, y0), (x0, y1), (x1, y0), (x1, y1)]
        ang = [cam.angles(u, v) for u, v in pts]
        if any(a is None for a in ang):
            continue  # a point beyond the lens's fold: not comparable
        flat = [x for a in ang for x in a]
        assert max(abs(a - b) for a, b in zip(roi.angles, flat)) <= TOL, "angles"
        sp = sinusoids(flat[:2], L) + sinusoids(flat[2:], L)
        assert len(roi.sparse) == len(sp) and max(abs(a - b) for a, b in zip(roi.sparse, sp)) <= TOL, "sparse"
        checked += 1
    return checked


def mostly_checked(checked, msgs, what="ROIs"):
    """At least 90 % of the ROIs of `msgs` were compared with f64 (with SPEC's fold rule a
    ROI is skipped only where the reference's inverse does not converge)."""
    total = sum(len(m.rois) for m in msgs)
    assert total > 0 and checked >= 0.9 * total, f"only {checked} of {total} {what} checked against f64"
    return checked


def check_frames(enc_r, infos, dets, n, L):
    got = {}
    wait_until(f"{n} encodings", lambda: (got.update({(m.header.stamp.sec, m.header.stamp.nanosec): m for m in valid(enc_r.take(N=1000))}) or len(got) >= n), 60)
    assert len(got) == n, len(got)
    return mostly_checked(sum(check_message(got[key], infos[key], det, L) for key, det in dets.items()), got.values())


def check(n):
    p = Peer()
    enc_r = p.reader("rt/kpe/encodings", T.RoiEncodingArray)
    diag_r = p.reader("rt/diagnostics", T.DiagnosticArray)
    p.wait_matched(enc_r, diag_r)

    # No parameter set applied yet: declaring the parameters at start-up is not one. The
    # newest report counts (reports pile up while the services are called); every value
    # seen is kept, to say on a timeout what did arrive.
    seen = []

    def sets_applied():
        values = []
        for a in valid(diag_r.take(N=100)):
            for st in a.status:
                v = {kv.key: kv.value for kv in st.values}
                if "parameter sets applied" in v:
                    values.append(v["parameter sets applied"])
        seen.extend(values)
        return values[-1] if values else None

    before = []
    wait_until("diagnostics", lambda: before.append(sets_applied()) or before[-1] is not None, 30)
    assert before[-1] == "0", f"parameter sets applied before any set: {before[-1]}"

    # Parameters: list, get, a refused set (out of range), a refused set (start-up only), a good set.
    names = p.call("list_parameters", T.ListParametersRequest, T.ListParametersResponse, T.ListParametersRequest()).result.names
    assert "num_frequencies" in names and "topics.output" in names, names
    if os.environ.get("KPE_PARAM_TABLE"):
        check_parameter_table(p, names, os.environ["KPE_PARAM_TABLE"])
    got = p.call("get_parameters", T.GetParametersRequest, T.GetParametersResponse, T.GetParametersRequest(names=["num_frequencies", "mode"]))
    assert got.values[0].integer_value == 4 and got.values[1].string_value == "sparse", got
    res = p.call("set_parameters", T.SetParametersRequest, T.SetParametersResponse,
                 T.SetParametersRequest(parameters=[T.Parameter(name="num_frequencies", value=pv_int(17))])).results[0]
    assert not res.successful and "num_frequencies" in res.reason, res
    res = p.call("set_parameters", T.SetParametersRequest, T.SetParametersResponse,
                 T.SetParametersRequest(parameters=[T.Parameter(name="topics.output", value=T.ParameterValue(type=4, string_value="/x"))])).results[0]
    assert not res.successful and "start-up" in res.reason, res
    res, sets_sent = p.call_counted("set_parameters", T.SetParametersRequest, T.SetParametersResponse,
                                    T.SetParametersRequest(parameters=[T.Parameter(name="num_frequencies", value=pv_int(3))]))
    res = res.results[0]
    assert res.successful, res
    got = p.call("get_parameters", T.GetParametersRequest, T.GetParametersResponse, T.GetParametersRequest(names=["num_frequencies"]))
    assert got.values[0].integer_value == 3, got
    # Applied between frames, at the node's next tick, which its diagnostics then count: once
    # for each tick that found a set waiting. A request sent again (its first reply lost) is
    # a set of its own, so up to `sets_sent` are counted, and at least one.
    since = len(seen)

    def reports_since_the_set():
        return f"{len(seen) - since} reports since the set, saying {seen[since:][-5:]}"

    def counted(v):
        return v is not None and 1 <= int(v) <= sets_sent

    wait_until(f"diagnostics counting the parameter set applied (sent {sets_sent} times)",
               lambda: counted(sets_applied()), 30, reports_since_the_set)

    infos, dets = {}, {}
    for i in range(n):
        s = stamp_of(i)
        infos[(s.sec, s.nanosec)] = camera_info(s)
        dets[(s.sec, s.nanosec)] = detections(s, i)
        p.info_w.write(infos[(s.sec, s.nanosec)])
        p.det_w.write(dets[(s.sec, s.nanosec)])
        time.sleep(0.01)
    checked = check_frames(enc_r, infos, dets, n, 3)
    assert checked >= n * 10, checked

    # Diagnostics: the three tasks, and the counts of what was just sent.
    def encoded_count():
        for a in valid(diag_r.take(N=100)):
            for s in a.status:
                if s.name == f"{NODE}: encoding":
                    v = {kv.key: kv.value for kv in s.values}
                    if int(v["frames encoded"]) >= n:
                        return a
        return None
    found = []
    wait_until("diagnostics with every frame", lambda: found.append(encoded_count()) or found[-1] is not None, 10)
    a = found[-1]
    names = [s.name for s in a.status]
    assert names == [f"{NODE}: inputs", f"{NODE}: encoding", f"{NODE}: outputs"], names
    v = {kv.key: kv.value for s in a.status for kv in s.values}
    assert int(v["detections received"]) == n and int(v["ros2 frames published"]) == n, v
    assert v["latency p50 (us)"] != "", v
    print(f"ok {n} frames, {checked} ROIs against f64; parameters and diagnostics checked", flush=True)


WARM_UP_FROM = -10**5  # warm-up frames: stamped before any frame of the stream, increasing


def warm_up(p, heard_log, timeout=90):
    """Until the listener has taken an encoding (its arrival log, `heard_log`, has a line):
    a warm-up frame every 0.2 s. A listener that sees the node's encodings writer matched on
    its side may not be matched on the writer's yet (with security, until the endpoints'
    keys are exchanged), and frames sent before then are not owed to it. The stream's first
    frame goes out once an encoding came back. Returns how many were sent."""
    end, j = time.monotonic() + timeout, 0
    while time.monotonic() < end:
        i = WARM_UP_FROM + j
        p.info_w.write(camera_info(stamp_of(i)))
        p.det_w.write(detections(stamp_of(i), i))
        j += 1
        due = time.monotonic() + 0.2
        while time.monotonic() < due:
            if os.path.exists(heard_log) and os.path.getsize(heard_log) > 0:
                return j
            time.sleep(0.01)
    sys.exit(f"warm-up: no encoding came back in {timeout} s")


def publish(n, rate, first=0, p=None):
    p = p or Peer()
    p.wait_matched()
    if os.environ.get("KPE_WARM_UP"):
        # KPE_WARM_UP: the listener's arrival log (tests/scripts/link_down.sh).
        print(f"warm-up: {warm_up(p, os.environ['KPE_WARM_UP'])} frames", flush=True)
    else:
        time.sleep(0.3)
    # KPE_PEER_ORDER=detections-first: each frame's detections, then 50 ms later its camera
    # info (as two DDS topics may arrive in either order).
    info_last = os.environ.get("KPE_PEER_ORDER") == "detections-first"
    # KPE_SENT_LOG: a file where each frame's index and monotonic send time go (link_down.sh).
    sent_log = open(os.environ["KPE_SENT_LOG"], "w") if os.environ.get("KPE_SENT_LOG") else None
    for i in range(first, first + n):
        s = stamp_of(i)
        if info_last:
            p.det_w.write(detections(s, i))
            time.sleep(0.05)
            p.info_w.write(camera_info(s))
        else:
            p.info_w.write(camera_info(s))
            p.det_w.write(detections(s, i))
        if sent_log:
            sent_log.write(f"{i} {time.monotonic()}\n")
            sent_log.flush()
        time.sleep(1.0 / rate)
    # A reliable writer that leaves takes its unacknowledged samples with it: on a lossy
    # link repairs take seconds, so with KPE_PEER_ACK_WAIT=1 (tests/scripts/lossy_link.sh)
    # the publisher stays until every reader has acknowledged, or 30 s.
    acked = True
    if os.environ.get("KPE_PEER_ACK_WAIT") == "1":
        acked = all(acknowledged(w, 30) for w in (p.info_w, p.det_w))
    time.sleep(0.5)
    print(f"sent {n}" + ("" if acked else " (not all acknowledged within 30 s)"), flush=True)


def latency(n, topic):
    from cyclonedds.core import ReadCondition, SampleState, ViewState, InstanceState, WaitSet

    p = Peer()
    # Both the node and the relay answer with a RoiEncodingArray of the same size, so this
    # process's own decoding costs the same on both paths.
    r = p.reader("rt" + topic, T.RoiEncodingArray, RELIABLE)
    p.wait_matched(r)

    def now():  # stamps from the clock: never older than an earlier run's
        t = time.time_ns()
        return T.Time(sec=t // 10**9, nanosec=t % 10**9)

    p.info_w.write(camera_info(now()))
    time.sleep(0.5)
    ws = WaitSet(p.dp)
    ws.attach(ReadCondition(r, SampleState.Any | ViewState.Any | InstanceState.Any))
    times = []
    for i in range(n + 20):
        msg = detections(now(), i)
        t0 = time.perf_counter()
        p.det_w.write(msg)
        while not r.take(N=1):
            if ws.wait(duration(seconds=5)) == 0:
                sys.exit(f"no reply on {topic}")
        dt = time.perf_counter() - t0
        if i >= 20:
            times.append(dt * 1e6)
        time.sleep(0.002)
    times.sort()
    print(f"{topic} p50 {times[len(times) // 2]:.1f} p99 {times[int(len(times) * 0.99)]:.1f}", flush=True)


def load(topic, boxes, rate, secs):
    """The load benchmark's peer: detections of `boxes` boxes at `rate` Hz for `secs` seconds
    (one message built up front, only its stamp changed, so the peer's own cost stays low),
    each reply on `topic` matched to its send time by the header stamp. Prints one line,
    ending with the size of a reply (CDR bytes)."""
    from cyclonedds.core import ReadCondition, SampleState, ViewState, InstanceState, WaitSet

    import struct
    from types import SimpleNamespace as NS

    reply_bytes = [0]

    def stamp_only(data, has_header=True, use_version_2=None):
        # The reply's header stamp, read straight from the CDR (after the 4-byte encapsulation
        # header; its second byte says the byte order), so decoding 1.6 MB replies in Python
        # does not become the benchmark's limit. Content is checked by the node tests.
        reply_bytes[0] = len(data)
        sec, nsec = struct.unpack_from("<iI" if data[1] & 1 else ">iI", data, 4)
        return NS(header=NS(stamp=NS(sec=sec, nanosec=nsec)))

    T.RoiEncodingArray.deserialize = staticmethod(stamp_only)
    p = Peer()
    r = p.reader("rt" + topic, T.RoiEncodingArray, KEEP_ALL)
    # The relay takes no camera info: wait for the detections and the replies only.
    wait_until("the replier", lambda: p.det_w.get_matched_subscriptions() and r.get_matched_publications())
    base = time.time_ns()
    p.info_w.write(camera_info(T.Time(sec=base // 10**9, nanosec=base % 10**9)))
    time.sleep(0.5)
    msg = detections(T.Time(sec=0, nanosec=0), 0, boxes)
    # Serialised once: each write patches the header stamp (right after the 4-byte
    # encapsulation header) into the cached bytes, so serialising 100 boxes in Python for
    # every frame does not become the benchmark's limit either.
    cdr = {}

    def cached(use_version_2=None):
        if "b" not in cdr:
            cdr["b"] = bytearray(type(msg).serialize(msg, use_version_2=use_version_2))
        struct.pack_into("<iI" if cdr["b"][1] & 1 else ">iI", cdr["b"], 4,
                         msg.header.stamp.sec, msg.header.stamp.nanosec)
        return bytes(cdr["b"])

    msg.serialize = cached
    ws = WaitSet(p.dp)
    ws.attach(ReadCondition(r, SampleState.Any | ViewState.Any | InstanceState.Any))
    sent, lat = {}, []

    def drain():
        for m in r.take(N=100):
            if hasattr(m, "header"):
                k = (m.header.stamp.sec, m.header.stamp.nanosec)
                if k in sent:
                    lat.append((time.perf_counter() - sent.pop(k)) * 1e6)

    n = max(1, int(rate * secs))
    start = time.perf_counter()
    for i in range(n):
        t = base + (i + 1) * 1_000_000  # distinct stamps, 1 ms apart, after the camera info
        msg.header.stamp = T.Time(sec=t // 10**9, nanosec=t % 10**9)
        sent[(msg.header.stamp.sec, msg.header.stamp.nanosec)] = time.perf_counter()
        p.det_w.write(msg)
        due = start + (i + 1) / rate
        while (left := due - time.perf_counter()) > 0:
            ws.wait(duration(microseconds=int(left * 1e6) + 1))
            drain()
    sending = time.perf_counter() - start
    end = time.perf_counter() + 3.0
    while sent and time.perf_counter() < end:
        ws.wait(duration(milliseconds=50))
        drain()
    lat.sort()
    q = lambda f: lat[min(len(lat) - 1, int(len(lat) * f))] if lat else float("nan")
    print(f"load {topic} boxes {boxes} rate {rate:g} sent {n} got {len(lat)} "
          f"p50 {q(0.5):.0f} p99 {q(0.99):.0f} sent_at {n / sending:.1f} bytes {reply_bytes[0]}",
          flush=True)


def clock(timeout, log_path, done_path):
    """Receives /clock (best effort, as ROS 2's clock QoS) until a tick at the last log time of
    the replayed file `log_path` came or, the replay having ended (`done_path` exists), what
    it sent has been taken; or `timeout`. Prints the count, the wall-time rate and the log
    times."""
    from mcap.reader import make_reader
    with open(log_path, "rb") as f:
        last = make_reader(f).get_summary().statistics.message_end_time
    dp = DomainParticipant()
    qos = Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(100),
              Policy.DataRepresentation(use_cdrv0_representation=True))
    r = DataReader(dp, Topic(dp, "rt/clock", T.Clock), qos=qos)
    print("listening", flush=True)
    got, times, ended = [], [], None
    end = time.monotonic() + timeout
    while time.monotonic() < end and not (got and got[-1] >= last):
        new = [m for m in r.take(N=100) if hasattr(m, "clock")]
        for m in new:
            got.append(m.clock.sec * 1_000_000_000 + m.clock.nanosec)
            times.append(time.monotonic())
        if ended is None and os.path.exists(done_path):
            ended = time.monotonic()
        # The replay has exited, so all it sent is in this process's socket already: one
        # empty take after a short wait ends it.
        if ended is not None and not new and time.monotonic() - ended > 0.2:
            break
        time.sleep(0.005)
    assert len(got) >= 2, f"{len(got)} /clock messages"
    assert got == sorted(got), "the clock went backwards"
    rate = (len(got) - 1) / (times[-1] - times[0])
    print(f"clock {len(got)} messages at {rate:.1f} Hz, log time {got[0]} .. {got[-1]}", flush=True)


def simtime(secs):
    """Against a node run with use_sim_time: its first diagnostics say no /clock came yet;
    then /clock runs at ten times wall speed from 1000 s, and the diagnostics' stamps follow
    it (within a tick of the latest clock sent), far from wall time. Detections at 10 Hz of
    wall time with a bad camera info (fx 0): the detections rate is per simulated second (about 1),
    and the warning they cause reaches /rosout stamped on the clock."""
    dp = DomainParticipant()
    qos = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(1),
              Policy.DataRepresentation(use_cdrv0_representation=True))
    w = DataWriter(dp, Topic(dp, "rt/clock", T.Clock), qos=qos)
    det_w = DataWriter(dp, Topic(dp, "rt/detections", T.Detection2DArray), qos=RELIABLE)
    info_w = DataWriter(dp, Topic(dp, "rt/camera/camera_info", T.CameraInfo), qos=RELIABLE)
    diag = DataReader(dp, Topic(dp, "rt/diagnostics", T.DiagnosticArray), qos=KEEP_ALL)
    rosout = DataReader(dp, Topic(dp, "rt/rosout", T.Log), qos=KEEP_ALL)

    def value(m, key):
        return next((v.value for st in m.status for v in st.values if v.key == key), None)

    before = []
    wait_until("diagnostics before any /clock", lambda: before.extend(valid(diag.take(N=10))) or before, 30)
    note = value(before[0], "clock")
    assert note == "use_sim_time: no /clock message yet", note
    assert before[0].header.stamp.sec == 0, before[0].header.stamp
    wait_until("kpe_node's /clock subscription", lambda: w.get_matched_subscriptions() and det_w.get_matched_subscriptions()
               and info_w.get_matched_subscriptions())
    bad = camera_info(T.Time(sec=1000))
    bad.k[0] = 0.0  # fx 0: every frame skipped for a bad calibration, a warning to /rosout
    info_w.write(bad)
    start, sent, stamps, logs, i = time.monotonic(), [], [], [], 0
    while time.monotonic() - start < secs:
        t = 1000.0 + 10.0 * (time.monotonic() - start)
        w.write(T.Clock(clock=T.Time(sec=int(t), nanosec=int((t % 1) * 1e9))))
        sent.append((time.monotonic(), t))
        if i % 5 == 0 and time.monotonic() - start > 1.0:
            det_w.write(detections(T.Time(sec=int(t), nanosec=0), i, 2))
        i += 1
        for m in valid(diag.take(N=10)):
            stamps.append((m.header.stamp.sec + m.header.stamp.nanosec * 1e-9, value(m, "clock"), value(m, "detections rate (Hz)")))
        logs += [l for l in rosout.take(N=100) if hasattr(l, "msg")]
        time.sleep(0.02)
    assert stamps, "no diagnostics while /clock ran"
    sim = [(s, c, r) for s, c, r in stamps if c and c.startswith("/clock")]
    assert len(sim) >= secs - 2, stamps
    for s, c, _ in sim:
        # Within the last 1.5 s of wall time of what was sent: 15 s of this clock.
        assert 1000.0 <= s <= sent[-1][1] and s >= 1000.0, (s, c)
        assert f"{int(s)}." in c, (s, c)
    # Detections came at 10 per wall second, 1 per simulated second.
    rates = [float(r) for _, _, r in sim[2:-1]]
    assert rates and all(0.3 <= r <= 2.5 for r in rates), sim
    warned = [l for l in logs if l.level == 30]
    assert warned, [l.msg for l in logs]
    for l in warned:
        assert 1000 <= l.stamp.sec <= sent[-1][1], (l.stamp, l.msg)
    print(f"simtime {len(sim)} diagnostics on /clock, stamps {sim[0][0]:.2f} .. {sim[-1][0]:.2f}; "
          f"clock sent up to {sent[-1][1]:.2f}; detections rates {rates} per simulated second; "
          f"rosout warning stamped {warned[0].stamp.sec}.{warned[0].stamp.nanosec:09d}", flush=True)


def listen(n_enc, n_det, timeout, frames=None, inputs=False):
    """Counts what arrives. With `frames`, the encodings must be exactly those of frames
    0..frames-1 as `publish` sends them, once each, in stamp order, each checked in f64
    (`frames` -1: of the first frames, as many as arrived). With `inputs` (a replay that
    republishes its log), each encoding is checked in f64 against the camera info and the
    detections of its stamp that came with it."""
    p = Peer()
    enc_r = p.reader("rt/kpe/encodings", T.RoiEncodingArray)
    det_r = p.reader("rt/detections", T.Detection2DArray)
    info_r = p.reader("rt/camera/camera_info", T.CameraInfo)
    print(f"peer: Cyclone DDS {peer_version()}, participant {getattr(p.dp, 'guid', '?')}", flush=True)
    if os.environ.get("KPE_PEER_WAIT_NODE") == "1":
        # The node's writers reach this participant once its diagnostics do (with security,
        # after the handshake and the key exchange, which take seconds under load): a
        # volatile writer owes a reader that matched late nothing.
        diag_r = p.reader("rt/diagnostics", T.DiagnosticArray)
        wait_until("the node's diagnostics", lambda: valid(diag_r.take(N=10)), 60)
        time.sleep(1.0)
    print("listening", flush=True)  # the scripts start the publishers after this line
    enc, det, info = [], [], []
    end = time.monotonic() + timeout
    first_last, arrived = [], {}
    while (len(enc) < n_enc or len(det) < n_det) and time.monotonic() < end:
        new = valid(enc_r.take(N=100))
        if new:
            first_last = [first_last[0] if first_last else time.monotonic(), time.monotonic()]
            arrived.update({index_of(m.header.stamp): time.monotonic() for m in new})
        enc += new
        det += valid(det_r.take(N=100))
        info += valid(info_r.take(N=100))
        time.sleep(0.01)
    if len(enc) < n_enc or len(det) < n_det:
        print(f"listener: timed out after {timeout:.0f} s", flush=True)
    time.sleep(0.5)  # anything more would be a duplicate or an extra
    enc += valid(enc_r.take(N=1000))
    det += valid(det_r.take(N=1000))
    info += valid(info_r.take(N=1000))
    stamps = [(m.header.stamp.sec, m.header.stamp.nanosec) for m in enc]
    spread = f"{first_last[1] - first_last[0]:.2f}" if first_last else "n/a"
    print(f"arrived {len(enc)} encodings, {len(set(stamps))} distinct, over {spread} s", flush=True)
    if os.environ.get("KPE_SENT_LOG"):
        # Each frame's latency, from the publisher's send (same host, same monotonic clock)
        # to its encoding's arrival here.
        with open(os.environ["KPE_SENT_LOG"]) as f:
            sent = {int(i): float(t) for i, t in (line.split() for line in f)}
        lat = sorted(arrived[i] - sent[i] for i in arrived if i in sent)
        if lat:
            p99 = lat[min(len(lat) - 1, int(0.99 * len(lat)))]
            print(f"latency per frame: max {lat[-1]:.3f} s, p99 {p99:.3f} s over {len(lat)} frames", flush=True)
    assert len(set(stamps)) == len(enc), "an encoding twice"
    assert all(len(m.rois) > 0 and m.num_frequencies == 4 for m in enc)
    checked = 0
    if frames is not None:
        want = [stamp_of(i) for i in range(len(enc) if frames < 0 else frames)]
        wanted = [(s.sec, s.nanosec) for s in want]
        missing = [i for i, w in enumerate(wanted) if w not in stamps]
        assert stamps == wanted, f"not every frame, once, in order: missing frames {missing}"
        for i, (m, s) in enumerate(zip(enc, want)):
            checked += check_message(m, camera_info(s), detections(s, i), 4)
        mostly_checked(checked, enc)
    if inputs:
        key = lambda m: (m.header.stamp.sec, m.header.stamp.nanosec)
        infos, dets = {key(m): m for m in info}, {key(m): m for m in det}
        for m in enc:
            if key(m) in infos and key(m) in dets:
                checked += check_message(m, infos[key(m)], dets[key(m)], 4)
        mostly_checked(checked, enc)
    rois = sum(len(m.rois) for m in enc)
    print(f"received {len(enc)} encodings, {len(det)} detections, {len(info)} camera infos; "
          f"{checked} of {rois} ROIs checked against f64", flush=True)
    if len(enc) < n_enc:
        # As for the detections below: the first ones lost tell a late match.
        got = sorted((m.header.stamp.sec, m.header.stamp.nanosec) for m in enc)
        print(f"encodings received: first stamps {got[:2]}, last {got[-2:]}, "
              f"{len(got)} of {n_enc}", flush=True)
    if len(det) < n_det:
        # Which were lost tells a late match (the first ones) from a lost sample (any other).
        got = sorted((m.header.stamp.sec, m.header.stamp.nanosec) for m in det)
        print(f"detections received: first stamp {got[:1]}, last {got[-1:]}, "
              f"{len(got)} of {n_det}", flush=True)


def diag(key, secs):
    """The value the node's diagnostics give for KEY (the first report holding it)."""
    dp = DomainParticipant()
    r = DataReader(dp, Topic(dp, "rt/diagnostics", T.DiagnosticArray), qos=KEEP_ALL)
    found = []

    def look():
        for m in r.take(N=10):
            found.extend(v.value for st in m.status for v in st.values if v.key == key)
        return found

    wait_until(f"diagnostics with {key}", look, secs)
    print(f"{key}={found[0]}", flush=True)


def index_of(stamp):
    """The frame number `publish` gave a stamp (stamp_of's inverse)."""
    t = stamp.sec * 10**9 + stamp.nanosec - 1_750_000_000 * 10**9
    return round(t / 33_333_333)


def arrivals(secs, outage_file, p=None, ready=None):
    """Through a link outage (tests/scripts/link_down.sh): takes encodings for `secs`
    (the publisher's warm-up frames, numbered below 0, only go to the arrival log), each
    checked in f64, none twice, in stamp order; then reads the outage's monotonic
    start and end from `outage_file` and prints how many frames came before, during and
    after it, how soon after recovery the first one came, and the node's count of inputs
    lost in transit from its latest diagnostics."""
    p = p or Peer()
    enc_r = p.reader("rt/kpe/encodings", T.RoiEncodingArray)
    diag_r = p.reader("rt/diagnostics", T.DiagnosticArray)
    print(f"peer: Cyclone DDS {peer_version()}", flush=True)
    # "listening" once the node's encodings writer matched: the publisher starts after it,
    # and frames the node published before this reader matched are not owed to it.
    wait_until("kpe_node's encodings writer", lambda: has_match(enc_r, "publications"), 120)
    print("listening", flush=True)
    if ready:
        ready.set()
    got, lost = [], None
    # KPE_ARRIVED_LOG: a file where each encoding's frame index and arrival time go, as they
    # come (benches/secure_outages.sh waits on it).
    arrived_log = open(os.environ["KPE_ARRIVED_LOG"], "w") if os.environ.get("KPE_ARRIVED_LOG") else None
    end = time.monotonic() + secs
    while time.monotonic() < end:
        now = time.monotonic()
        new = [(index_of(m.header.stamp), now, m) for m in valid(enc_r.take(N=100))]
        if arrived_log and new:
            arrived_log.write("".join(f"{i} {t}\n" for i, t, _ in new))
            arrived_log.flush()
        got += [a for a in new if a[0] >= 0]  # not the publisher's warm-up frames
        for a in valid(diag_r.take(N=100)):
            for st in a.status:
                lost = {kv.key: kv.value for kv in st.values}.get("input messages lost in transit", lost)
        time.sleep(0.01)
    idx = [i for i, _, _ in got]
    assert len(set(idx)) == len(idx), "an encoding twice"
    assert idx == sorted(idx), "out of order"
    checked = sum(check_message(m, camera_info(stamp_of(i)), detections(stamp_of(i), i), 4) for i, _, m in got)
    mostly_checked(checked, [m for _, _, m in got])
    with open(outage_file) as f:
        down, up = (float(x) for x in f.read().split())
    before = sum(1 for _, t, _ in got if t < down)
    during = sum(1 for _, t, _ in got if down <= t < up)
    after = [t for _, t, _ in got if t >= up]
    first = f"{after[0] - up:.2f}" if after else "never"
    if os.environ.get("KPE_SENT_LOG"):
        # Every frame sent outside the outage arrived: before it (more than 50 ms before the
        # filter went up, so it was past the node's input by then) and after it.
        with open(os.environ["KPE_SENT_LOG"]) as f:
            sent = [(int(i), float(t)) for i, t in (line.split() for line in f)]
        # After it: from the first frame that arrived after recovery on (after an outage past
        # the peers' lease that waits for rediscovery); whether that was the first one sent
        # after recovery is said too.
        sent_after = [i for i, t in sent if t >= up]
        got_after = [i for i, t, _ in got if t >= up and i in set(sent_after)]
        resumed_at = got_after[0] if got_after else None
        outside = [i for i, t in sent if t < down - 0.05] + [i for i in sent_after if resumed_at is not None and i >= resumed_at]
        missing = sorted(set(outside) - set(idx))
        assert not missing, f"frames sent outside the outage never arrived: {missing}"
        first_sent = "no"
        if sent_after and resumed_at == sent_after[0]:
            arrived = next(t for i, t, _ in got if i == resumed_at)
            first_sent = f"yes, {arrived - dict(sent)[resumed_at]:.3f} s after it was sent"
        print(f"sent {len(sent)} frames, {len(outside)} outside the outage: every one arrived; "
              f"the first sent after recovery arrived: {first_sent}", flush=True)
    print(f"outage {up - down:.1f} s: {before} frames before, {during} during, {len(after)} after; "
          f"first after recovery in {first} s; {checked} ROIs checked against f64; "
          f"diagnostics: input messages lost in transit {lost}", flush=True)


def publish_and_listen(n, rate, secs, outage_file):
    """`publish` and `arrivals` on one participant (benches/secure_outages.sh): with two
    secured Cyclone 0.10 participants, their lease expiring in every outage makes them
    authenticate each other again each time, and Cyclone 0.10.2 crashes now and then doing
    so (cyclonedds#1548), which is not what the bench measures."""
    p = Peer()
    ready = threading.Event()
    listener = threading.Thread(target=arrivals, args=(secs, outage_file, p, ready))
    listener.start()
    if not ready.wait(150):
        sys.exit("the listener never matched the node's encodings writer")
    publish(n, rate, 0, p)
    listener.join()


def slow(secs):
    """A subscriber that reads one encoding a second from a reader that holds five (keep
    all, resource limits): it stops acknowledging, as a stalled process would."""
    p = Peer()
    qos = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepAll,
              Policy.ResourceLimits(max_samples=5, max_instances=1, max_samples_per_instance=5),
              Policy.DataRepresentation(use_cdrv0_representation=True))
    r = DataReader(p.dp, Topic(p.dp, "rt/kpe/encodings", T.RoiEncodingArray), qos=qos)
    print("listening", flush=True)
    n, end, read = 0, time.monotonic() + secs, set()
    while time.monotonic() < end:
        got = valid(r.take(N=1))
        n += len(got)
        read.update(index_of(m.header.stamp) for m in got)
        time.sleep(1.0)
    # What it missed, by its own count: the frames of the publisher's log it never read.
    sent = os.environ.get("KPE_SENT_LOG")
    total = sum(1 for _ in open(sent)) if sent else 0
    print(f"slow subscriber read {n} encodings; by its own count it missed {total - len(read)} of {total}", flush=True)
    os._exit(0)  # Cyclone's participant teardown can hang on a reader left full


if __name__ == "__main__":
    mode = sys.argv[1]
    if mode == "check":
        check(int(sys.argv[2]))
    elif mode == "publish":
        first = int(sys.argv[5]) if len(sys.argv) > 5 and sys.argv[4] == "--from" else 0
        publish(int(sys.argv[2]), float(sys.argv[3]), first)
    elif mode == "arrivals":
        arrivals(float(sys.argv[2]), sys.argv[3])
    elif mode == "publish_and_listen":
        publish_and_listen(int(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4]), sys.argv[5])
    elif mode == "slow":
        slow(float(sys.argv[2]))
    elif mode == "simtime":
        simtime(float(sys.argv[2]))
    elif mode == "clock":
        clock(float(sys.argv[2]), sys.argv[3], sys.argv[4])
    elif mode == "listen":
        frames = int(sys.argv[6]) if len(sys.argv) > 6 and sys.argv[5] == "--frames" else None
        inputs = sys.argv[5:6] == ["--inputs"]
        listen(int(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4]), frames, inputs)
    elif mode == "latency":
        latency(int(sys.argv[2]), sys.argv[3])
    elif mode == "diag":
        diag(sys.argv[2], float(sys.argv[3]))
    elif mode == "load":
        load(sys.argv[2], int(sys.argv[3]), float(sys.argv[4]), float(sys.argv[5]))
    else:
        sys.exit(__doc__)
