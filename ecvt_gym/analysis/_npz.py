"""The file format of the analysis results: one compressed ``.npz`` archive per result."""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["save_compressed_npz"]


def save_compressed_npz(path: str | Path, **arrays: np.ndarray) -> Path:
    """Write ``arrays`` (by name) to a compressed ``.npz`` archive; returns the file written.

    numpy appends ``.npz`` to a name without it; the path returned is that file's.
    """
    path = Path(path)
    np.savez_compressed(path, **arrays)
    return path if path.suffix == ".npz" else path.with_name(path.name + ".npz")
