"""What an MCAP file's chunks hold, read by the Python `mcap` library: the compression of
each chunk, the number of messages, and a SHA-256 over every message (topic, log and publish
time, sequence, data) in file order, so files that differ only in compression compare equal.
Prints JSON {"compressions": [...], "messages": N, "sha256": hex}.

usage: mcap_payloads.py FILE.mcap
"""

import hashlib
import json
import sys

from mcap.records import Channel, Chunk, Message
from mcap.stream_reader import StreamReader, breakup_chunk


def main():
    compressions, channels, digest, n = set(), {}, hashlib.sha256(), 0
    with open(sys.argv[1], "rb") as f:
        for record in StreamReader(f, emit_chunks=True, validate_crcs=True).records:
            inner = [record]
            if isinstance(record, Chunk):
                compressions.add(record.compression)
                inner = breakup_chunk(record, validate_crc=True)
            for r in inner:
                if isinstance(r, Channel):
                    channels[r.id] = r.topic
                elif isinstance(r, Message):
                    n += 1
                    head = f"{channels[r.channel_id]} {r.log_time} {r.publish_time} {r.sequence} "
                    digest.update(head.encode() + r.data)
    print(json.dumps({"compressions": sorted(compressions), "messages": n, "sha256": digest.hexdigest()}))


if __name__ == "__main__":
    main()
