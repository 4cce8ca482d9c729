"""The auvmission command line (a thin click layer over the library)."""

from __future__ import annotations

import _thread
import os
import signal
import sys
from typing import Any

from cli.signals import _interrupt, ignore_further_interrupts
from cli.streams import report_stream_full, stream_full


def _unraisable(info: Any) -> None:
    """An interrupt that landed in a finaliser or weakref callback is not printed as an ignored
    exception with its traceback: it is raised again, where the program can handle it."""
    if isinstance(info.exc_value, KeyboardInterrupt):
        _thread.interrupt_main()  # handled at the main thread's next check, not in this hook
        return
    sys.__unraisablehook__(info)


def _closed_standard_streams() -> list[int]:
    """Standard input, output and error that the program was started without (``>&-``), each now
    the null device: a file the program opens later would otherwise take its number, and what is
    printed would go into that file."""
    closed = []
    for fd in (0, 1, 2):
        try:
            os.fstat(fd)
        except OSError:
            closed.append(fd)
    for fd in closed:
        null = os.open(os.devnull, os.O_RDWR)  # the lowest free number: fd itself
        if null != fd:
            os.dup2(null, fd)
            os.close(null)
    return closed


def run() -> None:
    """The ``auvmission`` program: an interrupt (SIGINT, SIGTERM) at any moment, even while the
    program loads or exits, ends it with one line and no traceback; a standard output that is
    closed, or full (a full disk, a file size limit), is one ``Error:`` line too."""
    closed = _closed_standard_streams()
    if 1 in closed:  # found by an audit: --json went to standard error
        os.write(2, b"Error: standard output is closed: give it a file or /dev/null (>/dev/null)\n")
        os._exit(1)
    if 2 in closed and sys.stderr is None:  # found by an audit: progress bars failed on None, and
        # click wrote the Error: line to standard output; warnings and errors now go unseen
        sys.stderr = open(2, "w", encoding="utf-8", errors="backslashreplace", closefd=False)
    try:
        try:
            signal.signal(signal.SIGINT, _interrupt)
            signal.signal(signal.SIGTERM, _interrupt)
            sys.unraisablehook = _unraisable
            from cli.main import main
        except KeyboardInterrupt:
            ignore_further_interrupts()
            sys.stderr.write("Error: interrupted; nothing was written\n")
            sys.stderr.flush()
            os._exit(1)  # nothing to clean up yet; a normal exit could report death by SIGINT
        try:
            main()
        except OSError as exc:  # --help or --version to a full output, before any command's net
            if not stream_full(exc):
                raise
            report_stream_full(exc)
            os._exit(1)
    finally:  # interpreter shutdown (thread joins, atexit) is not interrupted
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        _forget_caught_interrupts()


def _forget_caught_interrupts() -> None:
    """CPython remembers a KeyboardInterrupt that left any ``exec``'d or ``eval``'d string (the
    methods dataclasses and namedtuples build while modules load) as unhandled and, at the end
    of ``python -m auvmission``, kills the process with SIGINT: exit -2 after the program caught
    the interrupt, said so and exited with 1. Running a string clears that mark; an interrupt
    that really leaves the program sets it again on its way out."""
    exec("pass", {})
