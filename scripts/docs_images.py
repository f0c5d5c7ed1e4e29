"""Regenerate every image in docs/ from the package, each by the command the README shows:

  stick_slip_150kN_10rad_s.png  drilltwin simulate examples/thesis_8.5in.yaml --wob "150 kN" --speed "10 rad/s"
  stability_map.png             drilltwin stability-map examples/thesis_8.5in.yaml --n-wob 40 --n-speed 40
  plan_road_map.png             drilltwin plan examples/plan_thesis.yaml, drawn from its plan.json
                                (drilltwin.plots.plot_road_map)

Each command runs into a scratch folder; its figure is copied into docs/.
Usage: .venv/bin/python scripts/docs_images.py [IMAGE ...]    (default: every image)
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
THESIS = ROOT / "examples" / "thesis_8.5in.yaml"
PLAN = ROOT / "examples" / "plan_thesis.yaml"


def _drilltwin(*args: str) -> None:
    """Run the package's command line (the console script beside this interpreter)."""
    command = [str(Path(sys.executable).with_name("drilltwin")), *args]
    print("$", " ".join(command[1:]), flush=True)
    subprocess.run(command, cwd=ROOT, check=True)


def stick_slip(scratch: Path) -> Path:
    _drilltwin("simulate", str(THESIS), "--wob", "150 kN", "--speed", "10 rad/s", "--out", str(scratch))
    return scratch / "time_series.png"


def stability_map(scratch: Path) -> Path:
    _drilltwin("stability-map", str(THESIS), "--n-wob", "40", "--n-speed", "40", "--out", str(scratch))
    return scratch / "stability_map.png"


def road_map(scratch: Path) -> Path:
    from drilltwin.plots import plot_road_map

    _drilltwin("plan", str(PLAN), "--out", str(scratch))
    data = json.loads((scratch / "plan.json").read_text(encoding="utf-8"))
    return plot_road_map(data["plans"][0], scratch / "plan_road_map.png")


IMAGES = {"stick_slip_150kN_10rad_s.png": stick_slip, "stability_map.png": stability_map,
          "plan_road_map.png": road_map}
"""docs/ image name -> the function that draws it into a scratch folder and returns its path."""


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("images", nargs="*", metavar="IMAGE", help=f"some of: {', '.join(IMAGES)} (default: all)")
    names = parser.parse_args(argv).images or list(IMAGES)
    unknown = [n for n in names if n not in IMAGES]
    if unknown:
        parser.error(f"unknown image(s) {', '.join(unknown)}: valid are {', '.join(IMAGES)}")
    for name in names:
        with tempfile.TemporaryDirectory(prefix="docs_images_") as scratch:
            shutil.copyfile(IMAGES[name](Path(scratch)), DOCS / name)
        print(f"wrote {DOCS / name}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
