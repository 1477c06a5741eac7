"""An RTPS sniffer for diagnosing DDS traffic inside the test namespace (no tcpdump there):
one line per UDP datagram received on loopback, with its ports, vendor, participant and
submessages, and the sequence numbers of DATA, HEARTBEAT and ACKNACK. Needs root (an
AF_PACKET socket): use it only inside tests/scripts/netns.sh.

usage: rtps_sniff.py OUT SECONDS [MARKER]   (tests/scripts/node_fastdds.sh runs it with SNIFF=1)
       With MARKER, until SECONDS pass or SIGTERM: counts the RTPS datagrams and those whose
       bytes hold MARKER, and prints "sniff: N RTPS datagrams, M with the marker".
"""
import signal
import socket
import struct
import sys
import time

NAMES = {0x01: "PAD", 0x06: "ACKNACK", 0x07: "HEARTBEAT", 0x08: "GAP", 0x09: "INFO_TS",
         0x0c: "INFO_SRC", 0x0e: "INFO_DST", 0x12: "NACK_FRAG", 0x13: "HB_FRAG",
         0x15: "DATA", 0x16: "DATA_FRAG"}


def describe(sid, flags, body):
    """A submessage's name, with the fields worth reading for reliability."""
    e = "<" if flags & 1 else ">"
    name = NAMES.get(sid, hex(sid))
    if sid == 0x07 and len(body) >= 28:
        _, first, _, last, count = struct.unpack(e + "iIiIi", body[8:28])
        return f"{name}(r={body[0:4].hex()},w={body[4:8].hex()},{first}..{last},#{count},F={flags >> 1 & 1})"
    if sid == 0x06 and len(body) >= 20:
        _, base, bits = struct.unpack(e + "iII", body[8:20])
        return f"{name}(r={body[0:4].hex()},w={body[4:8].hex()},base={base},n={bits})"
    if sid == 0x15 and len(body) >= 20:
        _, sn = struct.unpack(e + "iI", body[12:20])
        return f"{name}(r={body[4:8].hex()},w={body[8:12].hex()},sn={sn})"
    if sid == 0x0e:
        return f"{name}({body[:12].hex()})"
    return name


def submessages(rtps):
    at, out = 20, []
    while at + 4 <= len(rtps):
        sid, flags = rtps[at], rtps[at + 1]
        (length,) = struct.unpack(("<" if flags & 1 else ">") + "H", rtps[at + 2:at + 4])
        out.append(describe(sid, flags, rtps[at + 4:at + 4 + length]))
        if length == 0:
            break
        at += 4 + length
    return out


def rtps_of(frame):
    """(source port, destination port, RTPS message) of an Ethernet frame on lo, or None."""
    ip = frame[14:]
    if len(ip) < 20 or ip[9] != 17:
        return None
    ihl = (ip[0] & 15) * 4
    sport, dport = struct.unpack(">HH", ip[ihl:ihl + 4])
    rtps = ip[ihl + 8:]
    return (sport, dport, rtps) if rtps[:4] == b"RTPS" else None


def main(path, secs, marker=None):
    s = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.ntohs(0x0003))
    s.bind(("lo", 0))
    s.settimeout(0.5)
    end = time.time() + secs
    stop = []
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    seen = marked = 0
    with open(path, "w") as out:
        while time.time() < end and not stop:
            try:
                frame, addr = s.recvfrom(65535)
            except socket.timeout:
                continue
            got = None if addr[2] == socket.PACKET_OUTGOING else rtps_of(frame)
            if got:
                sport, dport, rtps = got
                seen += 1
                marked += marker is not None and marker in rtps
                out.write(f"{time.time():.3f} {sport}->{dport} v{rtps[6:8].hex()} {rtps[8:20].hex()} "
                          f"{' '.join(submessages(rtps))}\n")
                out.flush()


    if marker is not None:
        print(f"sniff: {seen} RTPS datagrams, {marked} with the marker", flush=True)


if __name__ == "__main__":
    main(sys.argv[1], float(sys.argv[2]), sys.argv[3].encode() if len(sys.argv) > 3 else None)
