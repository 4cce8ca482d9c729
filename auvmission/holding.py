"""Holding SIGINT and SIGTERM back while outputs are put in place, and delivering them after.

:func:`signals_held` holds the signals inside a block and lists those that arrived;
:func:`deliver` then acts on the first one as its handler would have, turning a
``KeyboardInterrupt`` into :class:`OutputInterrupted` whose message says what the destination
holds. :mod:`auvmission.outputs` moves files in with them held, :mod:`auvmission.pictures` draws
with them held (matplotlib's state must not be left half-changed). Tests:
``tests/test_holding.py``; the writes that use them in ``tests/test_outputs.py``.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

__all__ = ["HELD_SIGNALS", "OutputInterrupted", "deliver", "signals_held"]


#: Signals held back while files are moved into place.
HELD_SIGNALS = tuple(s for s in (signal.SIGINT, getattr(signal, "SIGTERM", None)) if s is not None)


class OutputInterrupted(KeyboardInterrupt):
    """An interrupt (SIGINT, or SIGTERM turned into one) that arrived while outputs were written;
    its message says what the destination now holds."""


@contextmanager
def signals_held() -> Iterator[list[int]]:
    """Hold back SIGINT and SIGTERM inside the block; yields the list of signals that arrived.

    Only the main thread can handle signals; elsewhere nothing is held. Pass the list to
    :func:`deliver` after the block.
    """
    caught: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield caught
        return

    def hold(signum: int, frame: object) -> None:
        caught.append(signum)

    previous: dict[int, Any] = {}
    try:
        for s in HELD_SIGNALS:  # one by one, so that an interrupt half-way restores the first
            previous[s] = signal.signal(s, hold)
        yield caught
    finally:
        for s, handler in previous.items():
            signal.signal(s, signal.SIG_DFL if handler is None else handler)


def deliver(caught: list[int], message: str | None = None) -> None:
    """Act on the first signal held back by :func:`signals_held` as its handler would have.

    A ``KeyboardInterrupt`` the handler raises becomes :class:`OutputInterrupted` with
    ``message`` (when given).
    """
    if not caught:
        return
    signum = caught[0]
    handler = signal.getsignal(signum)
    if callable(handler):
        try:
            handler(signum, None)
        except KeyboardInterrupt:
            if message is None:
                raise
            raise OutputInterrupted(message) from None
    elif handler == signal.SIG_DFL:
        signal.raise_signal(signum)
