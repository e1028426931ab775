"""The on-disk cache of the gear tables (TVMS, loaded contact): folder, source digest, atomic writes.

A table is a pure function of the gear's fields, its grid and the code that computes it: the file name holds
a hash of all three (:func:`source_digest` hashes the sources), so an edited module or another numpy never
reuses an old table.  Files are written atomically (temporary file, then rename) and the folder is pruned to
the newest :data:`CACHE_MAX_FILES` tables of each kind.  An unreadable or unwritable cache is never an error:
the table is rebuilt.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from functools import lru_cache
from pathlib import Path

import numpy as np

__all__ = [
    "CACHE_DIR_ENV",
    "CACHE_MAX_FILES",
    "SHIPPED_TABLE_DIR",
    "cached_table_paths",
    "table_cache_dir",
    "source_digest",
    "save_npz_atomically",
]

#: environment variable naming the cache folder; ``"off"`` (or ``"0"``, ``""``) disables the disk cache
CACHE_DIR_ENV = "ECVT_GYM_CACHE_DIR"
_CACHE_FORMAT = 1
#: most tables of one kind kept on disk (about 70 kB each at the default TVMS grid); the oldest go first
CACHE_MAX_FILES = 64
#: read-only tables shipped with the package (the default pair's TVMS and EV loaded contact, written by
#: ``python -m ecvt_gym.gear.shipped_tables``): a first run reads them instead of compiling the slice kernels
SHIPPED_TABLE_DIR = Path(__file__).parent / "data" / "tables"


def table_cache_dir() -> Path | None:
    """Folder of the on-disk table cache, or None when disabled.

    ``$ECVT_GYM_CACHE_DIR`` if set (``off``, ``0`` or empty: no disk cache), else ``$XDG_CACHE_HOME/ecvt-gym``
    or ``~/.cache/ecvt-gym``.
    """
    value = os.environ.get(CACHE_DIR_ENV)
    if value is not None:
        return None if value.strip().lower() in ("", "0", "off", "none") else Path(value)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "ecvt-gym"


def cached_table_paths(file_name: str) -> tuple[Path | None, list[Path]]:
    """Where a table file is looked for: ``(writable user-cache path or None, paths to read in order)``.

    The user cache (:func:`table_cache_dir`) first, then the tables shipped with the package
    (:data:`SHIPPED_TABLE_DIR`, same file names: a table is found there only for the very gear, grid, code
    and numpy version it was made with).
    """
    folder = table_cache_dir()
    user = None if folder is None else folder / file_name
    reads = [] if user is None else [user]
    reads.append(SHIPPED_TABLE_DIR / file_name)
    return user, reads


@lru_cache(maxsize=4)
def source_digest(sources: tuple[str, ...]) -> str:
    """Hash of the cache format, the numpy version and the gear-package ``sources`` (file names in
    ``ecvt_gym/gear``) that decide a table."""
    h = hashlib.sha256(f"{_CACHE_FORMAT} numpy {np.__version__}".encode())
    here = Path(__file__).parent
    for name in sources:
        h.update((here / name).read_bytes())
    return h.hexdigest()


def save_npz_atomically(path: Path, arrays: dict[str, np.ndarray]) -> None:
    """Write a cache file atomically (temporary file + rename) and prune its folder to the
    :data:`CACHE_MAX_FILES` newest files of the same prefix (the name up to the first ``-``); an unwritable
    cache folder is silently skipped (the cache is an optimisation, never a requirement)."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=path.stem, suffix=".tmp", dir=path.parent)
        try:
            with os.fdopen(fd, "wb") as fh:
                np.savez(fh, **arrays)
            os.replace(tmp, path)
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)
        _prune_cache(path.parent, path.name.split("-", 1)[0])
    except OSError:
        pass


def _prune_cache(folder: Path, prefix: str) -> None:
    """Keep the :data:`CACHE_MAX_FILES` most recently written tables (a gear sweep must not fill the disk)."""
    files = sorted(folder.glob(f"{prefix}-*.npz"), key=lambda f: f.stat().st_mtime, reverse=True)
    for old in files[CACHE_MAX_FILES:]:
        old.unlink(missing_ok=True)
