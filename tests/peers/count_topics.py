"""Prints '<topic> <count>' for every channel of an MCAP file, read with mcap-ros2-support.

usage: count_topics.py FILE.mcap
"""

import collections
import sys

from mcap_ros2.reader import read_ros2_messages

counts = collections.Counter(m.channel.topic for m in read_ros2_messages(sys.argv[1]))
for topic, n in sorted(counts.items()):
    print(topic, n)
