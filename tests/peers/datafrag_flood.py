"""Hostile RTPS: crafted DATA_FRAG submessages that declare huge fragmented samples, sent as
raw UDP datagrams to the RTPS unicast ports of domain 0 on loopback (participant ids 0-15,
metatraffic and user ports), addressed to the SPDP participant reader that every DDS
participant has. Each forged writer (its own GUID prefix and entity id) sends the first
fragment of a sample declaring SIZE bytes. Run only inside a private network namespace.

With TARGET `user`, the fragments go to user-defined readers instead (entity keys 1-40, the
ids RustDDS gives the node's subscriptions), as an attack on a secured node would have to.

usage: datafrag_flood.py WRITERS SIZE [ROUNDS [TARGET]]   prints "sent N datagrams"
"""

import os
import socket
import struct
import sys

DOMAIN = 0
SPDP_READER = bytes([0x00, 0x01, 0x00, 0xC7])
DATA_FRAG = 0x16
FRAG_SIZE = 1024


def ports():
    base = 7400 + 250 * DOMAIN
    for pid in range(16):
        yield base + 10 + 2 * pid  # metatraffic unicast
        yield base + 11 + 2 * pid  # user unicast


def datagram(prefix, writer_key, sn, size, reader=SPDP_READER):
    header = b"RTPS" + bytes([2, 3]) + bytes([0x01, 0x0F]) + prefix
    payload = b"\x00\x03\x00\x00" + bytes(FRAG_SIZE - 4)  # PL_CDR_LE header, then zeros
    body = struct.pack(
        "<HH4s4siIIHHI",
        0,  # extraFlags
        28,  # octetsToInlineQos: from after this field to the inline QoS / payload
        reader,
        writer_key + b"\xc2",
        0,
        sn,  # writerSN (high, low)
        1,  # fragmentStartingNum
        1,  # fragmentsInSubmessage
        FRAG_SIZE,
        size,  # sampleSize: what the receiver is asked to reserve
    ) + payload
    # flags: little endian (0x01); no inline QoS, no key.
    sub = struct.pack("<BBH", DATA_FRAG, 0x01, len(body)) + body
    return header + sub


def main():
    writers, size = int(sys.argv[1]), int(sys.argv[2])
    rounds = int(sys.argv[3]) if len(sys.argv) > 3 else 1
    user = len(sys.argv) > 4 and sys.argv[4] == "user"
    readers = [bytes([0, 0, k, 0x04]) for k in range(1, 41)] if user else [SPDP_READER]
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sent = 0
    targets = list(ports())
    for r in range(rounds):
        for w in range(writers):
            prefix = os.urandom(12)
            for reader in readers:
                d = datagram(prefix, struct.pack(">I", w + 1)[1:], r + 1, size, reader)
                for port in targets:
                    s.sendto(d, ("127.0.0.1", port))
                    sent += 1
    print(f"sent {sent} datagrams")


if __name__ == "__main__":
    main()
