"""Counts what a cut-short MCAP file still holds, with the Python `mcap` library: the
complete Chunk records before the first unreadable record, and the Message records inside
them (every chunk decompressed and CRC-checked). Prints JSON {"chunks": C, "messages": M}.

usage: count_chunks.py FILE.mcap
"""

import json
import sys

from mcap.records import Chunk, Message
from mcap.stream_reader import StreamReader, breakup_chunk


def main():
    chunks = messages = 0
    with open(sys.argv[1], "rb") as f:
        try:
            for record in StreamReader(f, emit_chunks=True, validate_crcs=True).records:
                if isinstance(record, Chunk):
                    inner = breakup_chunk(record, validate_crc=True)
                    chunks += 1
                    messages += sum(isinstance(r, Message) for r in inner)
        except Exception as e:  # the cut: a record that ends past the file
            print(f"stopped at {type(e).__name__}", file=sys.stderr)
    print(json.dumps({"chunks": chunks, "messages": messages}))


if __name__ == "__main__":
    main()
