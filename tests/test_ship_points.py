"""The hull's point scatterers (shipsim.ship.points) against the po backend's RCS against aspect: the aspect-averaged
agreement stated in docs/ship-model.md (LCU 1610, 3 GHz, V, radar 20 m high at 5 km, free space)."""

import importlib.util
import math
import os

import numpy as np
import pytest

from shipsim.ship import model as M
from shipsim.ship.points import aspect_rcs, hull_points, lobe_mean


def test_lobe_mean_is_the_azimuth_mean_of_cos_p():
    phi = np.linspace(-np.pi, np.pi, 2_000_001)
    for p in (1.0, 2.0, 37.5, 1000.0):
        assert float(lobe_mean(p)) == pytest.approx(np.mean(np.maximum(np.cos(phi), 0) ** p), rel=1e-4)


def test_points_average_to_the_plates():
    m = M.lcu1610()
    g = math.atan2(20.0, 5000.0)
    s = hull_points(m, 0.1, grazing_rad=g)
    b = np.arange(0.0, 360.0, 0.0005)
    from shipsim.ship.points import plate_features

    plates, _ = plate_features(*m.mesh(), 0.1, g)
    assert np.mean(aspect_rcs(s, b, g)) == pytest.approx(sum(p["sigma"] for p in plates), rel=0.02)
    assert s.positions[:, 2].min() >= 0.0 and len(s) < 400


def test_finished_point_set_is_cached_on_disk(tmp_path, monkeypatch):
    """The second build of the same hull's points loads them from the cache (no rebuild: the builder is not
    called), bit-identical to the computed set; a damaged cache file is a miss and is rebuilt."""
    from shipsim.ship import points as P

    monkeypatch.setenv("SHIPSIM_CACHE_DIR", str(tmp_path))
    m = M.lcu1610()
    first = hull_points(m, 0.1, grazing_rad=0.004)
    files = list((tmp_path / "hull_points").glob("*.bin"))
    assert len(files) == 1
    calls = []
    real = P._hull_points
    monkeypatch.setattr(P, "_hull_points", lambda *a: calls.append(1) or real(*a))
    again = hull_points(m, 0.1, grazing_rad=0.004)
    assert calls == []
    for name in ("positions", "rcs", "normals", "lobe_exponent"):
        np.testing.assert_array_equal(getattr(again, name), getattr(first, name))
    assert again.labels == first.labels and again.source == first.source
    other = hull_points(m, 0.1, grazing_rad=0.01)  # another grazing angle: another key, computed
    assert calls == [1] and not np.array_equal(other.normals, first.normals)
    files[0].write_bytes(files[0].read_bytes()[:-8])  # truncated: a miss, rebuilt
    hull_points(m, 0.1, grazing_rad=0.004)
    assert calls == [1, 1]
    # entries that pass the checksum but are not a consistent point set: misses, rebuilt (no traceback)
    from shipsim import cache

    key = files[0].stem
    good = cache.load("hull_points", key)
    for bad in ({**good, "positions": good["positions"][:-1]}, {**good, "labels": np.array([255, 0], np.int64)},
                {k: v for k, v in good.items() if k != "labels"}, {**good, "rcs": -good["rcs"]}):
        cache.store("hull_points", key, bad)
        again = hull_points(m, 0.1, grazing_rad=0.004)
        np.testing.assert_array_equal(again.positions, first.positions)
    assert len(calls) == 6


def _po_rcs(bearings, freq=3.0e9):
    from shipsim import config
    from shipsim.backends.base import PoseBlock
    from shipsim.backends.free_space import path_gain
    from shipsim.constants import C0
    from shipsim.pipeline import build

    cfg = config.validate({"backend": "po", "sea": {"sea_state": 0}, "ship": {"speed_kn": 0.0, "rao": "closed_form"},
                           "duration_s": 0.01, "radar": {"carrier_hz": freq}, "geometry": {"range_m": 5000.0},
                           "po": {"max_facet_m": 5.0}})
    p = build.plan(cfg)
    be = build.build_backend(p)
    psi = np.radians(180.0 - bearings)
    c, s = np.cos(psi), np.sin(psi)
    R = np.zeros((bearings.size, 3, 3))
    R[:, 0, 0], R[:, 0, 1], R[:, 1, 0], R[:, 1, 1], R[:, 2, 2] = c, -s, s, c, 1.0
    ref = np.tile(np.array([5000.0, 0.0, 0.0]), (bearings.size, 1))
    pts = ref[:, None, :] + np.einsum("pij,nj->pni", R, p.scatterers.positions)
    blk = PoseBlock(np.zeros(bearings.size), pts, np.zeros_like(pts), ref, np.zeros_like(ref), R, np.zeros_like(ref))
    paths = be.paths(blk)
    lam = C0 / freq
    field = np.sum(paths.gain * np.exp(-2j * np.pi * paths.length / lam), axis=1)
    return np.abs(field) ** 2 / abs(path_gain(1.0, lam, 5000.0, 5000.0)) ** 2


@pytest.mark.rt
def test_points_agree_with_physical_optics_aspect_averaged():
    if importlib.util.find_spec("mitsuba") is None:
        if os.environ.get("CI"):
            raise RuntimeError("the PO comparison needs the rt extra in CI")
        pytest.skip("needs Mitsuba (the po backend)")
    fine = np.concatenate([c + np.arange(-0.5, 0.5, 0.005) for c in (0.0, 90.0, 180.0, 270.0)]) % 360
    b = np.unique(np.concatenate([np.arange(0.0, 360.0, 1.0) + 0.37, fine]))
    po = _po_rcs(b)
    g = math.atan2(20.0, 5000.0)
    pts = hull_points(M.lcu1610(), 0.1, grazing_rad=g)
    bf = np.arange(0.0, 360.0, 0.001)
    pr = aspect_rcs(pts, bf, g)

    def po_mean(lo, hi):
        sel = ((b - lo) % 360) < (hi - lo)
        x = (b[sel] - lo) % 360
        o = np.argsort(x)
        return np.trapezoid(po[sel][o], x[o]) / (x[o][-1] - x[o][0])

    def pt_mean(lo, hi):
        return float(np.mean(pr[((bf - lo) % 360) < (hi - lo)]))

    db = lambda x: 10 * math.log10(x)  # noqa: E731
    bb = np.append(b, b[0] + 360)
    whole = np.trapezoid(np.append(po, po[0]), bb) / 360
    assert abs(db(np.mean(pr)) - db(whole)) < 2.0
    for c in (90.0, 180.0, 270.0):  # the starboard beam, the stern, the port beam
        assert abs(db(pt_mean(c - 22.5, c + 22.5)) - db(po_mean(c - 22.5, c + 22.5))) < 3.5, c
