"""Standard output or error that cannot be written: a full disk or a file size limit (``>
/dev/full``, ``ulimit -f``). That is no bug of the program but its output's place: one ``Error:``
line, exit 1, and the files the command wrote stay (each is written whole, as when the reader of a
pipe goes away)."""

from __future__ import annotations

import errno
import os
import sys

#: What a write to a standard stream fails with when its place cannot take more.
FULL_ERRNOS = frozenset(
    code for code in (errno.ENOSPC, errno.EFBIG, getattr(errno, "EDQUOT", None)) if code is not None
)  # no EDQUOT on Windows


def stream_full(exc: BaseException) -> bool:
    """Whether an exception is a standard stream's full place (an OSError of ``FULL_ERRNOS`` with no
    file name: the writes to files the commands make name their path)."""
    return isinstance(exc, OSError) and exc.errno in FULL_ERRNOS and exc.filename is None


def report_stream_full(exc: OSError) -> None:
    """Say so on standard error, if it can still be written, and let nothing more reach either
    stream (the interpreter's last flush would fail again)."""
    reason = os.strerror(exc.errno or errno.ENOSPC)
    try:
        sys.stderr.write(
            f"Error: the command's output (standard output or error) cannot be written: {reason}; "
            "the files it wrote stay\n"
        )
        sys.stderr.flush()
    except (OSError, ValueError):
        pass
    quiet_standard_streams()


def quiet_standard_streams() -> None:
    """Point standard output and error at the null device (their buffered text is dropped), so
    that neither the exit nor the interpreter's last flush writes to them again."""
    null = os.open(os.devnull, os.O_WRONLY)
    for stream in (sys.stdout, sys.stderr):
        try:
            os.dup2(null, stream.fileno())
        except (OSError, ValueError):  # no file descriptor (a test's captured stream)
            pass
    os.close(null)
