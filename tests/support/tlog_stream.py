"""Stream a MAVLink telemetry log (.tlog) over UDP with pymavlink, paced by the log's own receive
times ``speedup`` times faster, as the link delivered it in the field:

    python -m tests.support.tlog_stream FILE.tlog udpout:127.0.0.1:14550 --speedup 25

Prints one JSON line: the packets sent, and the tlog time (Unix s) of the first one.
"""

from __future__ import annotations

import argparse
import json
import os
import time


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("tlog")
    parser.add_argument("connect")
    parser.add_argument("--speedup", type=float, default=25.0)
    args = parser.parse_args(argv)
    os.environ.setdefault("MAVLINK20", "1")
    from pymavlink import mavutil

    log = mavutil.mavlink_connection(args.tlog, dialect="ardupilotmega")
    packets = []
    while True:
        message = log.recv_match()
        if message is None:
            break
        if message.get_type() != "BAD_DATA":
            packets.append((float(message._timestamp), bytes(message.get_msgbuf())))
    out = mavutil.mavlink_connection(args.connect, dialect="ardupilotmega")
    start_wall, start_log = time.monotonic(), packets[0][0]
    for t_log, data in packets:
        wait = start_wall + (t_log - start_log) / args.speedup - time.monotonic()
        if wait > 0:
            time.sleep(wait)
        out.write(data)
    print(json.dumps({"packets": len(packets), "first_unix_s": start_log}), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
