"""auvmission.holding: SIGINT held back inside the block and delivered after it, as its handler
would have acted."""

from __future__ import annotations

import signal

import pytest

from auvmission.holding import HELD_SIGNALS, OutputInterrupted, deliver, signals_held


def test_a_signal_inside_the_block_is_held_and_listed() -> None:
    before = {s: signal.getsignal(s) for s in HELD_SIGNALS}
    with signals_held() as caught:
        signal.raise_signal(signal.SIGINT)  # would raise KeyboardInterrupt if it were not held
        assert caught == [signal.SIGINT]
    assert {s: signal.getsignal(s) for s in HELD_SIGNALS} == before


def test_deliver_raises_the_interrupt_with_the_message() -> None:
    with pytest.raises(OutputInterrupted, match="the folder is complete"):
        deliver([signal.SIGINT], "the folder is complete")
    with pytest.raises(KeyboardInterrupt) as raised:
        deliver([signal.SIGINT])
    assert type(raised.value) is KeyboardInterrupt


def test_nothing_caught_nothing_delivered() -> None:
    deliver([])
    deliver([], "unused")
