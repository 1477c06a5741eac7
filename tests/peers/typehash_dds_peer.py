"""Reads the USER_DATA of kpe_node's DDS endpoints from Cyclone DDS's discovery data, as
`ros2 topic info -v` on Jazzy shows each endpoint's type hash.

usage: typehash_dds_peer.py TOPIC... ; a DDS topic name (rt/..., rq/...Request, rr/...Reply)
       prints {topic: user data text} as JSON once every topic has an endpoint of the node
"""

import json
import sys
import time

from cyclonedds.builtin import BuiltinDataReader, BuiltinTopicDcpsPublication, BuiltinTopicDcpsSubscription
from cyclonedds.domain import DomainParticipant
from cyclonedds.qos import Policy


def main(topics):
    dp = DomainParticipant()
    readers = [BuiltinDataReader(dp, t) for t in (BuiltinTopicDcpsPublication, BuiltinTopicDcpsSubscription)]
    found = {}
    end = time.monotonic() + 30
    while set(found) != set(topics):
        if time.monotonic() > end:
            sys.exit(f"timed out: endpoints seen for {sorted(found)} of {sorted(topics)}")
        for r in readers:
            for e in r.take(N=100):
                if e.topic_name in topics and e.participant_key != dp.guid:
                    data = e.qos[Policy.Userdata].data if Policy.Userdata in e.qos else b""
                    found[e.topic_name] = data.decode("latin-1")
        time.sleep(0.05)
    print(json.dumps(found), flush=True)


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
