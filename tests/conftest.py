from __future__ import annotations

import os
from pathlib import Path

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")

ROOT = Path(__file__).resolve().parent.parent
SAMPLES = ROOT / "samples"
REFERENCE = SAMPLES / "reference"


@pytest.fixture
def reference_area() -> Path:
    return REFERENCE / "area.geojson"


@pytest.fixture
def reference_config() -> Path:
    return REFERENCE / "mission.toml"
