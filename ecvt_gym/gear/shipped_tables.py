"""The gear tables shipped with the package: the default pair's TVMS and its EV loaded contact.

A first run of the environment needs the TVMS of :class:`HelicalGearPair` and the loaded-contact tables of
:func:`ev_micro_geometry`; building them compiles the slice kernels (about 15 s of CPU on a 2-core machine).
The package ships them in :data:`ecvt_gym.gear._table_cache.SHIPPED_TABLE_DIR` under the cache's own
file names, which hash the gear, the grid, the gear sources and the numpy version: a shipped table is used
only where a fresh build would give the same numbers (elsewhere the table is built and cached as usual).

``python -m ecvt_gym.gear.shipped_tables`` rebuilds them (after a change to a gear source; a test says when).
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

from ecvt_gym.gear import _table_cache
from ecvt_gym.gear.geometry import HelicalGearPair

__all__ = ["write_shipped_tables"]


def _default_tables():
    """Build (or load) the shipped set: ``(MeshStiffness, LoadedContact)`` of the default pair."""
    from ecvt_gym.gear.loaded_contact import LoadedContact
    from ecvt_gym.gear.micro_geometry import ev_micro_geometry
    from ecvt_gym.gear.tvms import MeshStiffness

    gear = HelicalGearPair()
    return MeshStiffness(gear), LoadedContact(gear, ev_micro_geometry(gear))


def _clear_memory_caches() -> None:
    from ecvt_gym.gear import loaded_contact, tvms

    tvms._cached_build.cache_clear()
    loaded_contact._cached_tables.cache_clear()


def write_shipped_tables(folder: Path | None = None) -> list[Path]:
    """Build the shipped set afresh (no cache read) and write it to ``folder`` (default: the package's).

    The set is every table a first environment needs: the default pair's TVMS (16 Gauss slices), the TVMS the
    loaded contact builds on (32 slices) and the loaded-contact tables of the EV micro-geometry.
    """
    folder = _table_cache.SHIPPED_TABLE_DIR if folder is None else Path(folder)
    saved_env = os.environ.get(_table_cache.CACHE_DIR_ENV)
    saved_dir = _table_cache.SHIPPED_TABLE_DIR
    with tempfile.TemporaryDirectory() as tmp:
        os.environ[_table_cache.CACHE_DIR_ENV] = tmp
        _table_cache.SHIPPED_TABLE_DIR = Path(tmp) / "none"
        try:
            _clear_memory_caches()
            _default_tables()
        finally:
            _table_cache.SHIPPED_TABLE_DIR = saved_dir
            if saved_env is None:
                os.environ.pop(_table_cache.CACHE_DIR_ENV, None)
            else:
                os.environ[_table_cache.CACHE_DIR_ENV] = saved_env
            _clear_memory_caches()
        folder.mkdir(parents=True, exist_ok=True)
        for old in folder.glob("*.npz"):
            old.unlink()
        written = []
        for built in sorted(Path(tmp).glob("*.npz")):
            target = folder / built.name
            shutil.copyfile(built, target)
            written.append(target)
    return written


if __name__ == "__main__":
    for path in write_shipped_tables():
        print(f"wrote {path} ({path.stat().st_size / 1e3:.0f} kB)")
