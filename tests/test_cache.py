"""The verified on-disk array cache (shipsim.cache) and the hull plates kept in it."""

from __future__ import annotations

import os

import numpy as np
import pytest

from shipsim import cache


@pytest.fixture
def root(tmp_path, monkeypatch):
    monkeypatch.setenv("SHIPSIM_CACHE_DIR", str(tmp_path / "c"))
    return tmp_path / "c"


def test_round_trip_and_every_damage_is_a_miss(root):
    arrays = {"a": np.arange(12.0).reshape(3, 4), "i": np.array([3, -1, 7]), "z": np.array([1 + 2j]),
              "empty": np.zeros((0, 3))}
    k = cache.key_of({"what": "test"})
    path = cache.store("ns", k, arrays)
    assert path is not None and path.parent == root / "ns"
    back = cache.load("ns", k)
    assert set(back) == set(arrays)
    for name, a in arrays.items():
        np.testing.assert_array_equal(back[name], a)
        assert back[name].shape == a.shape
    assert cache.load("ns", cache.key_of({"what": "other"})) is None  # another key: no file
    blob = path.read_bytes()
    for bad in (blob[:-1], blob[:40], b"", blob[:-3] + bytes([blob[-3] ^ 1]) + blob[-2:],
                blob.replace(cache.MAGIC, b"x" * len(cache.MAGIC))):
        path.write_bytes(bad)
        assert cache.load("ns", k) is None
    path.write_bytes(blob)
    assert cache.decode(cache.key_of({"what": "other"}), blob) is None  # a file renamed to another key


def test_an_unwritable_cache_is_skipped(tmp_path, monkeypatch):
    f = tmp_path / "a_file"
    f.write_text("not a folder")
    monkeypatch.setenv("SHIPSIM_CACHE_DIR", str(f))
    assert cache.store("ns", "k", {"a": np.ones(2)}) is None
    assert cache.load("ns", "k") is None


def test_hull_plates_from_the_cache_equal_the_computed_ones(root):
    """The plates of a hull read back from the cache give the same points as computed ones; a damaged cache
    file is recomputed (and the points are the same again)."""
    from shipsim.ship import model, points

    hm = model.lcu1610()

    def pts():
        points._GEOMETRY.clear()
        s = points.hull_points(hm, 0.1, grazing_rad=0.004)
        return np.concatenate([s.positions.ravel(), s.rcs, s.normals.ravel(), s.lobe_exponent])

    a = pts()
    files = list((root / "hull_plates").iterdir())
    assert len(files) == 1
    b = pts()
    np.testing.assert_array_equal(a, b)
    files[0].write_bytes(files[0].read_bytes()[:-10])
    c = pts()
    np.testing.assert_array_equal(a, c)
    assert os.path.getsize(files[0]) > 100  # written again, whole
