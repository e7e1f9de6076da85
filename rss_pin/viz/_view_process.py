"""The live view's own program: ``python -m rss_pin.viz._view_process SPEC`` (started by
:class:`~rss_pin.viz.live.LiveView`, never by hand). It serves until its stdin closes."""

import json
import sys
import threading


def main() -> None:
    """Serve the live view: read the rows from shared memory until stdin closes (``python -m``)."""
    from .live import _serve

    spec = json.loads(sys.argv[1])
    stop = threading.Event()

    def watch_stdin():
        sys.stdin.read()  # returns at EOF: the loop's process closed it, or is gone
        stop.set()

    threading.Thread(target=watch_stdin, daemon=True).start()

    def ready(line: str) -> None:
        print(line, flush=True)

    _serve(spec["shm"], spec["kind"], spec["n"], spec["platform"], spec["layout"], spec["host"], spec["port"],
           ready, stop)


if __name__ == "__main__":
    main()
