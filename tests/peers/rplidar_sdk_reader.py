#!/usr/bin/env python3
"""Independent reader: Slamtec's SDK (PyPI `pyrplidarsdk`) reads an RPLIDAR on PORT.

Prints `revolution,angle_rad,range_m,quality` for REVS revolutions and exits; exit code 3
when the package is missing, 4 when the driver fails. Run in its own process: the wrapper
holds Python's lock while it waits on the port.
"""
import os
import sys
import time

try:
    import pyrplidarsdk
except ImportError:
    print("pyrplidarsdk not installed", file=sys.stderr)
    sys.exit(3)


def main():
    port, baud, revs = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    drv = pyrplidarsdk.RplidarDriver(port=port, baudrate=baud)
    if not drv.connect():
        print("connect failed", file=sys.stderr)
        sys.exit(4)
    info = drv.get_device_info()
    health = drv.get_health()
    print(f"# info {info} health {health}", file=sys.stderr)
    if not drv.start_scan():
        print("start_scan failed", file=sys.stderr)
        sys.exit(4)
    print("revolution,angle_rad,range_m,quality")
    got = 0
    deadline = time.monotonic() + 20.0
    while got < revs and time.monotonic() < deadline:
        data = drv.get_scan_data()
        if not data:
            continue
        angles, ranges, quality = data
        for a, r, q in zip(angles, ranges, quality):
            print(f"{got},{a!r},{r!r},{q}")
        got += 1
    sys.stdout.flush()
    drv.stop_scan()
    # No disconnect(): tearing the driver down can block; the process exit closes the port.
    os._exit(0 if got == revs else 4)


main()
