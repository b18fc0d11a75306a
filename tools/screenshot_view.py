"""Screenshot of a recording in a headless Rerun viewer (no screen needed).

Needs a Vulkan adapter: a GPU, or Mesa's software one (Debian: ``apt-get install
mesa-vulkan-drivers``). Analytics are off (``CI=1`` for the viewer, see
``sat_replay.views.recording.VIEWER_ENV``). Prints one JSON line.

    .venv/bin/python -m tools.screenshot_view REC.rrd OUT.png --time 400
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import sys
import time
from pathlib import Path

LOAD_WAIT_S = 10.0
"""The software rasterizer is slow: time for the viewer to load and draw the recording."""


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("rrd", type=Path)
    parser.add_argument("out", type=Path)
    parser.add_argument("--time", type=float, default=None, help="mission time to show, s")
    args = parser.parse_args()

    from sat_replay.views.recording import VIEWER_ENV

    os.environ.update(VIEWER_ENV)
    from rerun.experimental import ViewerClient

    rerun_cli = Path(sys.executable).with_name("rerun")
    started = time.perf_counter()
    viewer = ViewerClient.spawn(
        headless=True,
        port=free_port(),
        hide_welcome_screen=True,
        executable_path=str(rerun_cli) if rerun_cli.exists() else None,
    )
    try:
        viewer.open(str(args.rrd.resolve()))
        time.sleep(LOAD_WAIT_S)
        if args.time is not None:
            viewer.set_time("mission_time", duration=args.time, play_state="paused")
        else:
            viewer.set_time("mission_time", play_state="following")
        time.sleep(LOAD_WAIT_S / 3)
        viewer.save_screenshot(str(args.out.resolve()))
    finally:
        viewer.quit()
    print(
        json.dumps(
            {
                "screenshot": str(args.out),
                "rrd": str(args.rrd),
                "time_s": args.time,
                "seconds": round(time.perf_counter() - started, 1),
            }
        )
    )


if __name__ == "__main__":
    main()
