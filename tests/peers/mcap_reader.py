#!/usr/bin/env python3
"""Independent peer: the PyPI `mcap` and `mcap-ros2-support` packages read a flight record,
or write a ros2-style LaserScan file for replay.

`mcap_reader.py read FILE` prints one line per message `topic,log_time_ns,summary` where
summary is, for /scan, the LaserScan's range count, first range and frame (decoded from CDR
by mcap_ros2), for JSON topics the message's time (`t_s`, or the Foxglove `timestamp`) and
schema name; then `schema,NAME,ENCODING` per schema in the summary section,
`summary,CHUNKS,MESSAGES,CHANNELS` from the summary's statistics and indexes, and
`metadata,NAME,KEYS`.

`mcap_reader.py write-ros2 FILE N` writes N `sensor_msgs/msg/LaserScan` messages on
`/ros_scan` with mcap_ros2's writer (its default zstd chunks): 360 beams, ranges 1 + i/1000 m.

Exit 3 when the packages are missing.
"""
import json
import sys

try:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from mcap_ros2.writer import Writer as Ros2Writer
except ImportError:
    print("mcap / mcap-ros2-support not installed", file=sys.stderr)
    sys.exit(3)

LASER_SCAN = """std_msgs/Header header
float32 angle_min
float32 angle_max
float32 angle_increment
float32 time_increment
float32 scan_time
float32 range_min
float32 range_max
float32[] ranges
float32[] intensities
================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
"""


def json_time(msg):
    if "t_s" in msg:
        return repr(msg["t_s"])
    ts = msg.get("timestamp") or {}
    return f"{ts.get('sec', '-')}.{ts.get('nsec', 0):09d}"


def read(path):
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, message, msg in reader.iter_decoded_messages(topics=["/scan"]):
            print(f"{channel.topic},{message.log_time},{len(msg.ranges)},{msg.ranges[0]!r},{msg.header.frame_id}")
    with open(path, "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages():
            if channel.message_encoding == "json":
                print(f"{channel.topic},{message.log_time},{json_time(json.loads(message.data))},{schema.name}")
            elif channel.topic != "/scan":
                print(f"{channel.topic},{message.log_time},{schema.name}")
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
        for s in summary.schemas.values():
            print(f"schema,{s.name},{s.encoding}")
        stats = summary.statistics
        print(f"summary,{len(summary.chunk_indexes)},{stats.message_count},{len(summary.channels)}")
    with open(path, "rb") as f:
        for m in make_reader(f).iter_metadata():
            print(f"metadata,{m.name},{'|'.join(sorted(m.metadata))}")


def write_ros2(path, n):
    with open(path, "wb") as f:
        writer = Ros2Writer(f)
        schema = writer.register_msgdef("sensor_msgs/msg/LaserScan", LASER_SCAN)
        beams = 360
        for k in range(n):
            t_ns = 1_700_000_000_000_000_000 + k * 100_000_000
            msg = {
                "header": {"stamp": {"sec": t_ns // 10**9, "nanosec": t_ns % 10**9}, "frame_id": "laser"},
                "angle_min": -3.14159274,
                "angle_max": 3.14159274 - 6.28318548 / beams,
                "angle_increment": 6.28318548 / beams,
                "time_increment": 0.0,
                "scan_time": 0.1,
                "range_min": 0.02,
                "range_max": 12.0,
                "ranges": [1.0 + i / 1000.0 for i in range(beams)],
                "intensities": [],
            }
            writer.write_message("/ros_scan", schema, msg, log_time=t_ns, publish_time=t_ns)
        writer.finish()


if __name__ == "__main__":
    if sys.argv[1] == "read":
        read(sys.argv[2])
    elif sys.argv[1] == "write-ros2":
        write_ros2(sys.argv[2], int(sys.argv[3]))
    else:
        sys.exit(f"unknown mode {sys.argv[1]}")
