from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")
# pymavlink picks its wire protocol when first imported (test_formats uses it before the link does)
os.environ.setdefault("MAVLINK20", "1")

ROOT = Path(__file__).resolve().parent.parent
SAMPLES = ROOT / "samples"
REFERENCE = SAMPLES / "reference"


@pytest.fixture
def reference_area() -> Path:
    return REFERENCE / "area.geojson"


@pytest.fixture
def reference_config() -> Path:
    return REFERENCE / "mission.toml"


@pytest.fixture(autouse=True)
def _python_interrupt_handlers() -> Iterator[None]:
    """Every test starts with Python's own SIGINT and SIGTERM handling, whatever an earlier test
    (or a library it drove: Dask, multiprocessing) left installed, and gets it back after."""
    import signal

    previous = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous[0] if previous[0] is not None else signal.SIG_DFL)
        signal.signal(signal.SIGTERM, previous[1] if previous[1] is not None else signal.SIG_DFL)


@pytest.fixture(autouse=True)
def _the_first_vehicle_heard_at_once(monkeypatch: pytest.MonkeyPatch) -> None:
    """A link in a test takes the first vehicle heard without listening a heartbeat period more
    for a second one (1.2 s a connection; tests/test_link.py tests that listen on its own)."""
    import auvmission.link

    monkeypatch.setattr(auvmission.link, "OTHER_VEHICLE_WAIT_S", 0.0)
