from __future__ import annotations

import os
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
