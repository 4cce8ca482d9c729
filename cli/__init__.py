"""The auvmission command line (a thin click layer over the library)."""

from __future__ import annotations

import signal
import sys


def _terminate(signum: int, frame: object) -> None:
    raise KeyboardInterrupt  # SIGTERM ends a command like Ctrl-C: outputs complete or untouched


def run() -> None:
    """The ``auvmission`` program: an interrupt (SIGINT, SIGTERM) at any moment, even while the
    program loads or exits, ends it with one line and no traceback."""
    signal.signal(signal.SIGTERM, _terminate)
    try:
        try:
            from cli.main import main
        except KeyboardInterrupt:
            sys.stderr.write("Error: interrupted; nothing was written\n")
            sys.exit(1)
        main()
    finally:  # interpreter shutdown (thread joins, atexit) is not interrupted
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
