"""The program's interrupt handling, shared by the program (:func:`cli.run`) and the error
handling of every command (:mod:`cli.options`)."""

from __future__ import annotations

import signal


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt  # SIGTERM ends a command like Ctrl-C: outputs complete or untouched


def ignore_further_interrupts() -> None:
    """Once an interrupt is being reported, a second Ctrl-C does not interrupt the report or the
    exit. Only in the program (:func:`run`), not when the commands run in-process (tests)."""
    if signal.getsignal(signal.SIGINT) is _interrupt:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
