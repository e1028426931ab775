"""The gear tables shipped with the package are what the current code builds (names and numbers)."""

from __future__ import annotations

import numpy as np

from ecvt_gym.gear._table_cache import SHIPPED_TABLE_DIR
from ecvt_gym.gear.shipped_tables import write_shipped_tables


def test_shipped_tables_are_a_fresh_build(tmp_path):
    fresh = {p.name: p for p in write_shipped_tables(tmp_path)}
    shipped = {p.name: p for p in SHIPPED_TABLE_DIR.glob("*.npz")}
    assert sorted(fresh) == sorted(shipped), (
        "the shipped gear tables are stale (a gear source, the grid or numpy changed): "
        "run python -m ecvt_gym.gear.shipped_tables"
    )
    for name, path in fresh.items():
        with np.load(path) as a, np.load(shipped[name]) as b:
            assert sorted(a.files) == sorted(b.files)
            for key in a.files:
                np.testing.assert_allclose(b[key], a[key], rtol=1e-12, atol=0.0, err_msg=f"{name}:{key}")


def test_a_first_environment_reads_the_shipped_tables(tmp_path, monkeypatch):
    """With an empty user cache the default pair's tables come from the package (no rebuild, no write)."""
    from ecvt_gym.gear import HelicalGearPair, LoadedContact, MeshStiffness, ev_micro_geometry
    from ecvt_gym.gear.shipped_tables import _clear_memory_caches

    monkeypatch.setenv("ECVT_GYM_CACHE_DIR", str(tmp_path))
    _clear_memory_caches()
    try:
        gear = HelicalGearPair()
        ms = MeshStiffness(gear)
        lc = LoadedContact(gear, ev_micro_geometry(gear))
        assert not list(tmp_path.glob("*.npz"))  # nothing was built, so nothing was cached
        assert ms.table_n_per_m.shape == (32, 256) and lc.tables.n_cycles == 1
    finally:
        _clear_memory_caches()
