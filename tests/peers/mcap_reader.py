#!/usr/bin/env python3
"""Independent reader: the PyPI `mcap` and `mcap-ros2-support` packages read a flight record.

Prints one line per message `topic,log_time_ns,summary` where summary is, for /scan, the
LaserScan's range count and first range (decoded from CDR by mcap_ros2), for JSON topics the
message's `t_s`; then `metadata,NAME,KEYS`. Exit 3 when the packages are missing.
"""
import json
import sys

try:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
except ImportError:
    print("mcap / mcap-ros2-support not installed", file=sys.stderr)
    sys.exit(3)

with open(sys.argv[1], "rb") as f:
    reader = make_reader(f, decoder_factories=[DecoderFactory()])
    for schema, channel, message, msg in reader.iter_decoded_messages(topics=["/scan"]):
        print(f"{channel.topic},{message.log_time},{len(msg.ranges)},{msg.ranges[0]!r},{msg.header.frame_id}")
with open(sys.argv[1], "rb") as f:
    for schema, channel, message in make_reader(f).iter_messages():
        if channel.message_encoding == "json":
            print(f"{channel.topic},{message.log_time},{json.loads(message.data)['t_s']!r}")
        elif channel.topic != "/scan":
            print(f"{channel.topic},{message.log_time},{schema.name}")
with open(sys.argv[1], "rb") as f:
    for m in make_reader(f).iter_metadata():
        print(f"metadata,{m.name},{'|'.join(sorted(m.metadata))}")
