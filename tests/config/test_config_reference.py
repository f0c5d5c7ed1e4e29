"""docs/config_reference.md is what scripts/config_reference.py generates from the models now."""

import runpy
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_the_committed_reference_is_current():
    document = runpy.run_path(str(ROOT / "scripts" / "config_reference.py"))["document"]
    committed = (ROOT / "docs" / "config_reference.md").read_text(encoding="utf-8")
    assert committed == document(), "docs/config_reference.md is stale: run scripts/config_reference.py"


def test_the_reference_shows_unit_range_and_default():
    text = (ROOT / "docs" / "config_reference.md").read_text(encoding="utf-8")
    assert ("| `well.hole_size` | m (m, ft, in) | >= 0.0762 m (3 in) and <= 0.9144 m (36 in) | required | "
            "Hole (bit) size [m] |") in text
    assert "| `bit.blades` | - | >= 1 and <= 20, an integer | required |" in text
    assert ("| `simulation.time_step` | s (s, ms, min, h) | >= 1e-05 s (0.01 ms) and <= 10 s (10000 ms) | "
            "0.001 s |") in text
