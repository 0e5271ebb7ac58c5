#!/usr/bin/env python3
"""Independent peer: a Foxglove WebSocket protocol client on the PyPI `websockets` package.

`foxglove_client.py URL [--subprotocol NAME]... [--expect TOPIC]... [--garbage]
[--seconds S] [--timeout S]` connects offering the subprotocols (default
`foxglove.websocket.v1`), reads `serverInfo` and `advertise`, subscribes to every channel
(subscription id = 100 + channel id), and reads Message Data frames until each `--expect`
topic has had a message (or, with `--seconds`, for that long or until the server closes).
It prints

    subprotocol,NAME
    server,NAME,CAPABILITIES,SESSION_ID
    channel,ID,TOPIC,ENCODING,SCHEMA_NAME,SCHEMA_ENCODING,SCHEMA_TITLE   (one per channel)
    status,LEVEL,MESSAGE                                                (with --garbage)
    message,TOPIC,COUNT,FIRST_LOG_TIME_NS,SUMMARY                       (one per topic seen)

where SUMMARY tells what the first decoded JSON payload holds (ranges, entities, poses, the
status phase) or the byte count of a CDR one. With `--garbage` it first sends what a broken
client might (not JSON, an unknown channel, a binary frame, an unsupported op) and expects a
status answer to each before it subscribes.

Exit 0 when every expected topic was seen, 1 when not (naming them) or on a protocol
violation, 3 when `websockets` is missing, 4 when the server refused the handshake (prints
`refused,HTTP_STATUS`).
"""
import argparse
import json
import struct
import sys
import time

try:
    from websockets.exceptions import ConnectionClosed, InvalidStatus
    from websockets.sync.client import connect
except ImportError:
    print("websockets not installed", file=sys.stderr)
    sys.exit(3)


def fail(why):
    print(f"error: {why}", file=sys.stderr)
    sys.exit(1)


def recv_json(ws, deadline):
    while True:
        left = deadline - time.monotonic()
        if left <= 0:
            fail("timed out waiting for a JSON message")
        msg = ws.recv(timeout=left)
        if isinstance(msg, str):
            return json.loads(msg)


def summary(channel, payload):
    if channel["encoding"] != "json":
        return f"{len(payload)} bytes"
    m = json.loads(payload)
    name = channel["schemaName"]
    if name == "foxglove.LaserScan":
        return f"ranges {len(m['ranges'])} frame {m['frame_id']}"
    if name == "foxglove.SceneUpdate":
        return f"entities {len(m['entities'])}"
    if name == "foxglove.PosesInFrame":
        return f"poses {len(m['poses'])} frame {m['frame_id']}"
    if name == "foxglove.FrameTransform":
        return f"{m['parent_frame_id']}->{m['child_frame_id']}"
    if name == "morphoplan.LinkStatus":
        return f"phase {m['phase']} source {m['source']} cycles {m['cycles']}"
    return "keys " + " ".join(sorted(m))


def garbage(ws, channels, deadline):
    sends = [
        "not json",
        json.dumps({"op": "subscribe", "subscriptions": [{"id": 1, "channelId": 9999}]}),
        b"\x01\x02\x03",
        json.dumps({"op": "getParameters", "parameterNames": []}),
    ]
    for s in sends:
        ws.send(s)
        m = recv_json(ws, deadline)
        if m.get("op") != "status":
            fail(f"expected a status answer to {s!r}, got {m}")
        print(f"status,{m['level']},{m['message']}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("url")
    ap.add_argument("--subprotocol", action="append")
    ap.add_argument("--expect", action="append", default=[])
    ap.add_argument("--garbage", action="store_true")
    ap.add_argument("--seconds", type=float)
    ap.add_argument("--timeout", type=float, default=60.0)
    a = ap.parse_args()
    offered = a.subprotocol or ["foxglove.websocket.v1"]
    deadline = time.monotonic() + a.timeout
    try:
        ws = connect(a.url, subprotocols=offered, open_timeout=a.timeout, max_size=None)
    except InvalidStatus as e:
        print(f"refused,{e.response.status_code}")
        sys.exit(4)
    with ws:
        print(f"subprotocol,{ws.subprotocol}")
        info = recv_json(ws, deadline)
        if info.get("op") != "serverInfo":
            fail(f"first message is not serverInfo: {info}")
        print(f"server,{info['name']},{' '.join(info['capabilities'])},{info.get('sessionId', '')}")
        adv = recv_json(ws, deadline)
        if adv.get("op") != "advertise":
            fail(f"second message is not advertise: {adv}")
        channels = {c["id"]: c for c in adv["channels"]}
        for c in adv["channels"]:
            title = "-"
            if c.get("schemaEncoding") == "jsonschema":
                title = json.loads(c["schema"]).get("title", "-")
            print(f"channel,{c['id']},{c['topic']},{c['encoding']},{c['schemaName']},"
                  f"{c.get('schemaEncoding', '-')},{title}")
        if a.garbage:
            garbage(ws, channels, deadline)
        subs = [{"id": 100 + cid, "channelId": cid} for cid in channels]
        ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
        seen = {}
        end = time.monotonic() + a.seconds if a.seconds else deadline
        missing = set(a.expect)
        while (missing or a.seconds) and time.monotonic() < end:
            try:
                msg = ws.recv(timeout=max(end - time.monotonic(), 0.001))
            except (TimeoutError, ConnectionClosed):
                break
            if isinstance(msg, str):
                m = json.loads(msg)
                if m.get("op") == "status":
                    fail(f"unexpected status: {m}")
                continue
            if msg[0] != 0x01 or len(msg) < 13:
                fail(f"not a Message Data frame: {msg[:16]!r}")
            sub, log_ns = struct.unpack_from("<IQ", msg, 1)
            channel = channels.get(sub - 100)
            if channel is None:
                fail(f"a message for subscription {sub}, which was never made")
            topic = channel["topic"]
            if topic not in seen:
                seen[topic] = [0, log_ns, summary(channel, msg[13:])]
            seen[topic][0] += 1
            missing.discard(topic)
    for topic, (n, t, s) in sorted(seen.items()):
        print(f"message,{topic},{n},{t},{s}")
    if missing:
        fail("no message on " + " ".join(sorted(missing)))


if __name__ == "__main__":
    main()
