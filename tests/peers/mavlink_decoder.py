#!/usr/bin/env python3
"""Independent MAVLink decoder for tests/link_pymavlink_peer.rs: reads MAVLink bytes on
stdin, decodes them with pymavlink's generated common dialect (strict: a bad CRC or a
malformed frame is an error, exit 1), and prints one JSON object per message with the
sender's ids and every field, e.g.
{"mavpackettype": "HEARTBEAT", "srcSystem": 1, "srcComponent": 191, "type": 18, ...}"""
import json
import sys

from pymavlink.dialects.v20 import common


def main() -> int:
    data = sys.stdin.buffer.read()
    mav = common.MAVLink(None)
    mav.robust_parsing = False
    msgs = mav.parse_buffer(data) or []
    for m in msgs:
        d = m.to_dict()
        d["srcSystem"] = m.get_srcSystem()
        d["srcComponent"] = m.get_srcComponent()
        d["crc_ok"] = m.get_crc() is not None
        print(json.dumps(d, allow_nan=False, default=str))
    print(json.dumps({"mavpackettype": "END", "count": len(msgs), "bytes": len(data)}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
