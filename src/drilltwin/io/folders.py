"""Output folders: the well's data, the store and the keys are not for every user of the machine."""

from __future__ import annotations

from pathlib import Path

OUTPUT_FOLDER_MODE = 0o750
"""Mode of every output folder drilltwin creates (owner and group only)."""


def output_folder(path: str | Path) -> Path:
    """Create `path` and each missing parent with OUTPUT_FOLDER_MODE (Path.mkdir gives parents the
    umask's mode); an existing folder keeps its mode. Returns the path."""
    path = Path(path)
    for folder in reversed([path, *path.parents]):
        if not folder.exists():
            folder.mkdir(mode=OUTPUT_FOLDER_MODE, exist_ok=True)
    if not path.is_dir():
        raise NotADirectoryError(20, "the output folder exists and is not a folder", str(path))
    return path
