"""Scatterer sets: built-in model, YAML/CSV loading, mesh sampling and I/O, errors."""

import numpy as np
import pytest

from shipsim.errors import ConfigError
from shipsim.ship.hull import landing_craft_hull
from shipsim.ship.mesh import read_mesh, write_ply
from shipsim.ship.scatterers import landing_craft_scatterers, load_scatterers, sample_mesh


def test_builtin_landing_craft():
    s = landing_craft_scatterers()
    assert len(s) == 100
    lo, hi = s.positions.min(0), s.positions.max(0)
    assert hi[0] - lo[0] == pytest.approx(41.1 - 1.0, abs=0.01)  # hull 39.1 m plus the ramp overhang
    assert hi[1] - lo[1] == pytest.approx(8.8)
    assert hi[2] == pytest.approx(12.0) and np.all(s.rcs > 0)


def test_yaml_and_csv(tmp_path):
    y = tmp_path / "s.yaml"
    y.write_text("scatterers:\n  - {x_m: 1, y_m: 2, z_m: 3, rcs_m2: 4, label: mast}\n  - {x_m: 0, y_m: 0, z_m: 1, rcs_m2: 1}\n")
    s = load_scatterers(y)
    np.testing.assert_array_equal(s.positions[0], [1, 2, 3])
    assert s.labels == ["mast", "point"]
    c = tmp_path / "s.csv"
    c.write_text("x_m,y_m,z_m,rcs_m2,label\n1,2,3,4,a\n")
    assert load_scatterers(c).rcs[0] == 4
    bad = tmp_path / "b.csv"
    bad.write_text("x_m,y_m,rcs_m2\n1,2,3\n")
    with pytest.raises(ConfigError, match=r"b.csv: missing column 'z_m'"):
        load_scatterers(bad)
    bad.write_text("x_m,y_m,z_m,rcs_m2\n1,2,x,3\n")
    with pytest.raises(ConfigError, match=r"b.csv:2: expected numbers"):
        load_scatterers(bad)
    neg = tmp_path / "n.yaml"
    neg.write_text("scatterers:\n  - {x_m: 1, y_m: 2, z_m: 3, rcs_m2: -4}\n")
    with pytest.raises(ConfigError, match=r"RCS must be >= 0"):
        load_scatterers(neg)
    with pytest.raises(ConfigError, match=r"unknown scatterer file type '.txt'"):
        (tmp_path / "x.txt").write_text("")
        load_scatterers(tmp_path / "x.txt")


def test_mesh_roundtrip_and_sampling(tmp_path):
    v, f = landing_craft_hull()
    p = tmp_path / "hull.ply"
    write_ply(p, v, f)
    v2, f2 = read_mesh(p)
    np.testing.assert_allclose(v2, v, atol=1e-5)
    np.testing.assert_array_equal(f2, f)
    s = load_scatterers(p, num_points=500, seed=3)
    assert len(s) == 500
    # samples lie inside the mesh's bounding box, area-weighted and seeded
    assert np.all(s.positions >= v2.min(0) - 1e-9) and np.all(s.positions <= v2.max(0) + 1e-9)
    s2 = load_scatterers(p, num_points=500, seed=3)
    np.testing.assert_array_equal(s.positions, s2.positions)
    # outward normals: the box volume by the divergence theorem is positive
    tri = v[f]
    vol = np.sum(np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2]))) / 6
    assert vol > 0
    # a unit square sampled: uniform in x and y
    sq = sample_mesh(np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0.0]]), np.array([[0, 1, 2], [0, 2, 3]]),
                     20000, seed=1)
    assert abs(sq.positions[:, 0].mean() - 0.5) < 0.01 and abs(sq.positions[:, 1].mean() - 0.5) < 0.01
    obj = tmp_path / "sq.obj"
    obj.write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n")
    vo, fo = read_mesh(obj)
    assert fo.shape == (2, 3)


def test_aspect_dependent_rcs_law(tmp_path):
    import math

    from shipsim import config, scenario

    c = tmp_path / "lobe.csv"
    # a plate facing body +x (forward) with a cos^2 law, and an isotropic point
    c.write_text("x_m,y_m,z_m,rcs_m2,nx,ny,nz,lobe_exponent\n0,0,3,4,1,0,0,2\n0,0,3,4,1,0,0,0\n")
    s = load_scatterers(c)
    assert s.aspect_dependent
    radar = np.array([0.0, 0.0, 3.0])
    pos = np.array([[[100.0, 0.0, 3.0], [100.0, 0.0, 3.0]]])
    for yaw, expect in ((math.pi, 1.0), (math.pi - math.radians(60), math.cos(math.radians(60)) ** 2), (0.0, 0.0)):
        R = np.array([[[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0], [0, 0, 1]]])
        f = s.aspect_factor(R, pos, radar, radar, np.array([0, 1]))
        assert f[0, 0] ** 2 == pytest.approx(expect, abs=1e-12)  # power law sigma = rcs cos^p theta
        assert f[0, 1] == 1.0  # isotropic point
    # end to end: a run with the lobed set differs from the isotropic one and stays finite
    cfg = config.resolve({"duration_s": 0.2, "ship": {"scatterers": str(c)}, "backend": "image_method",
                          "sea": {"reflect": True}, "radar": {"noise": False},
                          "processing": {"spectrogram_length": 16, "spectrogram_hop": 4, "spectrogram_nfft": 32}})
    r = scenario.run(cfg)
    assert np.all(np.isfinite(r.cases[0].echo))
    iso = tmp_path / "iso.csv"
    iso.write_text("x_m,y_m,z_m,rcs_m2\n0,0,3,4\n0,0,3,4\n")
    cfg_iso = cfg.override({"ship.scatterers": str(iso)})
    r_iso = scenario.run(cfg_iso)
    # the lobed plate returns less than the isotropic point except broadside
    assert np.sum(np.abs(r.cases[0].echo) ** 2) < np.sum(np.abs(r_iso.cases[0].echo) ** 2)
    bad = tmp_path / "bad.csv"
    bad.write_text("x_m,y_m,z_m,rcs_m2,lobe_exponent\n0,0,3,4,2\n")
    with pytest.raises(ConfigError, match="lobe_exponent needs columns nx, ny, nz; missing 'nx'"):
        load_scatterers(bad)
