"""Scatterer sets: built-in model, YAML/CSV loading, mesh sampling and I/O, errors."""

import numpy as np
import pytest

from shipsim.errors import ConfigError
from shipsim.ship.hull import landing_craft_hull
from shipsim.ship.mesh import read_mesh, write_ply
from shipsim.ship.scatterers import (ScattererSet, SubmergedScatterersWarning, landing_craft_scatterers, load_scatterers,
                                      sample_mesh)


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
    assert s.labels == ("mast", "point")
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
    with pytest.warns(SubmergedScatterersWarning):  # the hull mesh reaches down to the keel
        s = load_scatterers(p, num_points=500, seed=3)
    assert len(s) == 500
    # samples lie inside the mesh's bounding box, area-weighted and seeded
    assert np.all(s.positions >= v2.min(0) - 1e-9) and np.all(s.positions <= v2.max(0) + 1e-9)
    with pytest.warns(SubmergedScatterersWarning):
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


def test_aspect_kernel_matches_its_numpy_twin():
    """The aspect lobe's numba kernel against its numpy twin (shipsim.ship.scatterers.aspect_factor_numpy): random
    rotations, points, bistatic legs (the sea-image paths) and monostatic ones, isotropic points among lobed ones,
    points behind their plate (factor 0), and the column-indexed form that reads the block's points ungathered."""
    from scipy.spatial.transform import Rotation

    from shipsim.ship.scatterers import ScattererSet, aspect_factor_numpy

    rng = np.random.default_rng(7)
    n, P = 40, 23
    s = ScattererSet(rng.uniform(-10, 10, (n, 3)), rng.uniform(0.1, 5, n), normals=rng.normal(size=(n, 3)),
                     lobe_exponent=np.where(rng.random(n) < 0.3, 0.0, rng.uniform(0.5, 40, n)))
    R = Rotation.random(P, random_state=3).as_matrix()
    pos = rng.uniform(-30, 30, (P, n, 3))
    idx = rng.integers(0, n, 61)
    radar = np.array([2000.0, -500.0, 20.0])
    image = rng.uniform(-3000, 3000, (P, idx.size, 3))
    for vin, vout in ((radar, radar), (radar, image), (image, radar)):
        want = aspect_factor_numpy(s, R, pos[:, idx], vin, vout, idx)
        got = s.aspect_factor(R, pos[:, idx], vin, vout, idx)
        np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-300)
        got_cols = s.aspect_factor(R, pos, vin, vout, idx, columns=idx)
        np.testing.assert_array_equal(got_cols, got)
        assert np.any(want == 0.0) and np.any(want == 1.0) and np.any((want > 0) & (want < 1))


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


def _refused(path, match):
    """read_mesh refuses ``path`` with a one-line ConfigError naming the file and matching ``match``."""
    with pytest.raises(ConfigError, match=match) as e:
        read_mesh(path)
    msg = str(e.value)
    assert "\n" not in msg and str(path) in msg, msg
    return msg


def _short_id(v):
    """Test ids: the expected-message pattern, not the file text."""
    if isinstance(v, str):
        return v[:50] if "\n" not in v else "file"
    return None


_OBJ_V6 = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\n"


def test_obj_relative_indices_count_back_from_the_last_vertex_read(tmp_path):
    p = tmp_path / "rel.obj"
    p.write_text(_OBJ_V6 + "f -4 -3 -2 -1\n")
    v, f = read_mesh(p)
    np.testing.assert_array_equal(f, [[2, 3, 4], [2, 4, 5]])  # vertices 3..6 (1-based)
    # relative to the vertices defined *so far*, and mixed with absolute and v/t/n forms
    p.write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nf -3/1 -2//1 -1/1/1\nv 0 1 0\nv 5 5 5\nf 1 -3 -2\n")
    v, f = read_mesh(p)
    np.testing.assert_array_equal(f, [[0, 1, 2], [0, 2, 3]])
    # the same mesh written with absolute indices reads the same
    p.write_text(_OBJ_V6 + "f -4 -3 -2 -1\n")
    q = tmp_path / "abs.obj"
    q.write_text(_OBJ_V6 + "f 3 4 5 6\n")
    np.testing.assert_array_equal(read_mesh(q)[1], read_mesh(p)[1])


@pytest.mark.parametrize("text, line, match", [
    (_OBJ_V6 + "f 0 1 2\n", 7, "index 0 is invalid"),
    (_OBJ_V6 + "f 1 2 3\nf -7 -1 -2\n", 8, "relative vertex index -7 reaches before the first vertex"),
    ("v 0 0 0\nf -1 -2 -3\nv 1 0 0\nv 0 1 0\n", 2, "relative vertex index -2"),
    (_OBJ_V6 + "f 1 2 7\n", 7, "vertex index 7 out of range: the file has 6 vertices"),
    ("v 0 0 0\nv 1 2\nv 0 1 0\nf 1 2 3\n", 2, "vertex needs 3 coordinates"),
    ("v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n", 2, "must be finite"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n", 4, "face needs at least 3 vertices"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 a 3\n", 4, "bad face line"),
], ids=_short_id)
def test_obj_bad_indices_and_vertices_are_refused_naming_the_line(tmp_path, text, line, match):
    p = tmp_path / "bad.obj"
    p.write_text(text)
    assert f"bad.obj:{line}:" in _refused(p, match)


def test_obj_without_faces_is_refused(tmp_path):
    p = tmp_path / "nof.obj"
    p.write_text(_OBJ_V6)
    _refused(p, "no faces")
    p.write_text("# empty\n")
    _refused(p, "no vertices")


_PLY_HEAD = "ply\nformat ascii 1.0\nelement vertex {nv}\nproperty float x\nproperty float y\nproperty float z\n" \
            "element face {nf}\nproperty list uchar int vertex_indices\nend_header\n"
_SQ = "0 0 0\n1 0 0\n1 1 0\n0 1 0\n"


def _ascii_ply(tmp_path, body, nv=4, nf=1, head=None, name="m.ply"):
    p = tmp_path / name
    p.write_text((head or _PLY_HEAD).format(nv=nv, nf=nf) + body)
    return p


def _binary_ply(tmp_path, verts, faces, name="b.ply", count_type="u1"):
    """Binary little-endian PLY with float32 x, y, z and per-face lists of any lengths (int32 indices)."""
    ct = {"u1": "uchar", "i4": "int"}[count_type]
    head = (f"ply\nformat binary_little_endian 1.0\nelement vertex {len(verts)}\nproperty float x\n"
            f"property float y\nproperty float z\nelement face {len(faces)}\nproperty list {ct} int vertex_indices\n"
            "end_header\n")
    body = np.asarray(verts, "<f4").tobytes()
    for fc in faces:
        body += np.array([len(fc)], "<" + count_type).tobytes() + np.asarray(fc, "<i4").tobytes()
    p = tmp_path / name
    p.write_bytes(head.encode() + body)
    return p


def test_ply_polygons_extra_properties_and_mixed_list_lengths(tmp_path):
    # ASCII quad + triangle, with an extra scalar face property after the list and an extra element
    head = ("ply\nformat ascii 1.0\ncomment made by hand\nelement vertex {nv}\nproperty double x\nproperty double y\n"
            "property double z\nproperty uchar red\nelement face {nf}\nproperty list uchar int vertex_indices\n"
            "property int flags\nelement edge 1\nproperty int vertex1\nproperty int vertex2\nend_header\n")
    p = _ascii_ply(tmp_path, "0 0 0 1\n1 0 0 2\n1 1 0 3\n0 1 0 4\n0 0 1 5\n4 0 1 2 3 7\n3 0 1 4 9\n0 1\n",
                   nv=5, nf=2, head=head)
    v, f = read_mesh(p)
    np.testing.assert_array_equal(v[4], [0, 0, 1])
    np.testing.assert_array_equal(f, [[0, 1, 2], [0, 2, 3], [0, 1, 4]])
    # binary: mixed list lengths go through the row-by-row reader, equal lengths through the fast path
    verts = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1]]
    for faces, count_type in (([[0, 1, 2, 3], [0, 1, 4]], "u1"), ([[0, 1, 2], [0, 1, 4]], "i4")):
        v, f = read_mesh(_binary_ply(tmp_path, verts, faces, count_type=count_type))
        np.testing.assert_allclose(v, verts)
        expect = [[fc[0], fc[k], fc[k + 1]] for fc in faces for k in range(1, len(fc) - 1)]
        np.testing.assert_array_equal(f, expect)


@pytest.mark.parametrize("body, nv, nf, match", [
    (_SQ + "3 0 1 -1\n", 4, 1, r"element 'face' row 0: vertex index -1 out of range \[0, 4\)"),
    (_SQ + "3 0 1 2\n3 0 2 4\n", 4, 2, r"element 'face' row 1: vertex index 4 out of range"),
    (_SQ + "3 0 1 2.5\n", 4, 1, r"row 0: vertex indices must be integers"),
    (_SQ + "3 0 1\n", 4, 1, r"truncated PLY body: the file ends in element 'face' row 0"),
    ("0 0 0\n1 0 0\n1 1\n", 4, 1, r"truncated PLY body: element 'vertex' needs 4 rows"),
    ("0 0 0\n1 nan 0\n1 1 0\n0 1 0\n3 0 1 2\n", 4, 1, r"element 'vertex' row 1: coordinates must be finite"),
    ("0 0 0\n1 0 0\ninf 1 0\n0 1 0\n3 0 1 2\n", 4, 1, r"element 'vertex' row 2: coordinates must be finite"),
    ("0 0 0\n1 x 0\n1 1 0\n0 1 0\n3 0 1 2\n", 4, 1, r"element 'vertex' row 1: expected numbers, got '1 x 0'"),
    (_SQ + "2 0 1\n", 4, 1, r"row 0: a face needs at least 3 vertices"),
    (_SQ, 4, 0, r"no faces"),
], ids=_short_id)
def test_ply_bad_ascii_bodies_are_refused_naming_the_element(tmp_path, body, nv, nf, match):
    _refused(_ascii_ply(tmp_path, body, nv, nf), match)


@pytest.mark.parametrize("head, match", [
    ("ply\nformat ascii 1.0\nelement vertex abc\nproperty float x\nend_header\n",
     r"header line 3: element 'vertex' count must be an integer >= 0, got 'abc'"),
    ("ply\nformat ascii 1.0\nelement vertex -2\nproperty float x\nend_header\n", r"count must be an integer >= 0"),
    ("ply\nformat ascii 1.0\nelement vertex 1\nproperty flaot x\nend_header\n",
     r"header line 4: unknown PLY property type 'flaot'"),
    ("ply\nformat ascii 1.0\nelement face 1\nproperty list uchar integer vertex_indices\nend_header\n",
     r"unknown PLY property type 'integer'"),
    ("ply\nformat ascii 1.0\nelement face 1\nproperty list float int vertex_indices\nend_header\n",
     r"list count type must be an integer type"),
    ("ply\nformat ascii 1.0\nproperty float x\nend_header\n", r"property before any element"),
    ("ply\nformat ascii 1.0\nelement vertex 1\nproperty float\nend_header\n", r"expected 'property <type> <name>'"),
    ("ply\nelement vertex 1\nproperty float x\nend_header\n", r"no 'format' line"),
    ("ply\nformat binary_big_endian 1.0\nelement vertex 0\nend_header\n", r"unsupported PLY format"),
    ("ply\nformat ascii 1.0\nelemnt vertex 1\nend_header\n", r"unknown PLY header line 'elemnt vertex 1'"),
    ("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nelement face 1\n"
     "property list uchar int vertex_indices\nend_header\n0 0\n1 0\n0 1\n3 0 1 2\n",
     r"needs 3 coordinates x, y, z; missing \['z'\]"),
    ("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n"
     "0 0 0\n1 0 0\n0 1 0\n", r"PLY has no face element"),
    ("plyfoo\nformat ascii 1.0\nend_header\n", r"first line must be 'ply'"),
    ("ply\nformat ascii 1.0\nelement vertex 1\n", r"not a PLY file"),
], ids=_short_id)
def test_ply_bad_headers_are_refused_in_one_line(tmp_path, head, match):
    p = tmp_path / "h.ply"
    p.write_text(head)
    _refused(p, match)


def test_ply_bad_binary_bodies_are_refused(tmp_path):
    verts = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]
    _refused(_binary_ply(tmp_path, verts, [[0, 1, -1]]), r"row 0: vertex index -1 out of range \[0, 4\)")
    _refused(_binary_ply(tmp_path, verts, [[0, 1, 2], [0, 2, 3, 9]]), r"row 1: vertex index 9 out of range")
    _refused(_binary_ply(tmp_path, [[0, 0, 0], [np.nan, 0, 0], [0, 1, 0]], [[0, 1, 2]]),
             r"element 'vertex' row 1: coordinates must be finite")
    p = _binary_ply(tmp_path, verts, [[0, 1, 2], [0, 2, 3]])
    full = p.read_bytes()
    p.write_bytes(full[:-3])  # cut inside the last face
    _refused(p, r"truncated PLY body: the file ends in element 'face' row 1")
    p.write_bytes(full[:full.index(b"end_header\n") + 11 + 20])  # cut inside the vertices
    _refused(p, r"truncated PLY body: element 'vertex' needs 4 rows of 12 bytes, the file ends in row 1")
    _refused(_binary_ply(tmp_path, verts, []), r"no faces")


def _submerged_warnings(fn, *a, **kw):
    """Call fn, return (result, [messages of the SubmergedScatterersWarnings it emitted])."""
    import warnings

    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        out = fn(*a, **kw)
    msgs = [str(w.message) for w in rec if issubclass(w.category, SubmergedScatterersWarning)]
    return out, msgs


def test_scatterers_below_the_waterline_are_reported_once(tmp_path):
    import math

    from shipsim.backends.free_space import free_space_paths
    from shipsim.ship.hull import box

    assert issubclass(SubmergedScatterersWarning, UserWarning)
    c = tmp_path / "sub.csv"
    c.write_text("x_m,y_m,z_m,rcs_m2\n0,0,-0.5,1\n1,0,2,1\n2,0,-3,1\n3,0,0,1\n")  # z = 0 is at, not below
    s, msgs = _submerged_warnings(load_scatterers, c)
    assert msgs == [f"{c}: 2 of 4 scatterers are below the waterline (body z < 0 m); "
                    "they return nothing while submerged"]
    # the claim holds: at rest (earth z = body z) exactly those two give no direct return
    from shipsim.backends.base import PoseBlock, apply_rules

    pos = s.positions[None] + np.array([1000.0, 0, 0])
    blk = PoseBlock(np.zeros(1), pos, np.zeros_like(pos), pos[:, 0], np.zeros((1, 3)), np.eye(3)[None])
    paths = apply_rules(free_space_paths(np.zeros(1), pos, np.zeros_like(pos), s.rcs, (0.0, 0.0, 10.0), 0.1), blk,
                        s, (0.0, 0.0, 10.0))
    np.testing.assert_array_equal(paths.gain[0] == 0, [True, False, True, False])
    y = tmp_path / "sub.yaml"
    y.write_text("scatterers:\n  - {x_m: 0, y_m: 0, z_m: -1, rcs_m2: 1}\n  - {x_m: 0, y_m: 0, z_m: 1, rcs_m2: 1}\n")
    assert _submerged_warnings(load_scatterers, y)[1] == [f"{y}: 1 of 2 scatterers are below the waterline "
                                                          "(body z < 0 m); they return nothing while submerged"]
    # mesh sampling: a box from z = -1 to z = 3; the count stated is the count sampled below z = 0, and it is
    # close to the submerged share of the area: (bottom 16 + four sides of 4 m x 1 m) / total 96 m^2
    v, f = box((-2.0, -2.0, -1.0), (2.0, 2.0, 3.0))
    sm, msgs = _submerged_warnings(sample_mesh, v, f, 4000, seed=2, source="box")
    n_below = int(np.sum(sm.positions[:, 2] < 0))
    assert msgs == [f"box: {n_below} of 4000 scatterers are below the waterline (body z < 0 m); "
                    "they return nothing while submerged"]
    share = (16.0 + 4 * 4.0 * 1.0) / (2 * 16.0 + 4 * 16.0)  # (bottom + submerged sides) / total area
    assert abs(n_below / 4000 - share) < 4 * math.sqrt(share * (1 - share) / 4000)
    # a mesh file gives one warning (not one from sampling and one from loading)
    p = tmp_path / "box.ply"
    write_ply(p, v, f)
    _, msgs = _submerged_warnings(load_scatterers, p, num_points=300, seed=1)
    assert len(msgs) == 1 and msgs[0].startswith(f"{p}: ") and " of 300 scatterers" in msgs[0]
    # nothing below: no warning
    assert _submerged_warnings(landing_craft_scatterers)[1] == []
    v2, f2 = box((-2.0, -2.0, 0.0), (2.0, 2.0, 3.0))
    assert _submerged_warnings(sample_mesh, v2, f2, 500, seed=0)[1] == []


def test_states_kernel_matches_its_numpy_twins_bit_for_bit():
    """scatterer_states' numba kernel (shipsim.ship._kinematics.states_kernel) against its numpy twins _rotate and
    _cross: random rotations, angular velocities and points, the same bits (the same IEEE operations in the same
    order); and the velocity is the time derivative of the position for a steady rotation (an independent check)."""
    from scipy.spatial.transform import Rotation

    from shipsim.ship._kinematics import states_kernel
    from shipsim.ship.kinematics import _cross, _rotate

    rng = np.random.default_rng(11)
    T, n = 37, 53
    R = Rotation.random(T, random_state=5).as_matrix()
    b = rng.uniform(-20, 20, (n, 3))
    ref, vref, w = rng.normal(size=(T, 3)) * 1e3, rng.normal(size=(T, 3)), rng.normal(size=(T, 3)) * 0.1
    pos, vel = np.empty((T, n, 3)), np.empty((T, n, 3))
    states_kernel(R, b, ref, vref, w, pos, vel)
    rel = _rotate(R, b)
    np.testing.assert_array_equal(pos, ref[:, None, :] + rel)
    np.testing.assert_array_equal(vel, vref[:, None, :] + _cross(w, rel))
    # a steady rotation about z at 0.2 rad/s: d/dt (R(t) b) by central differences equals w x (R b)
    om, h = 0.2, 1e-4
    ts = np.array([1.0 - h, 1.0, 1.0 + h])
    Rz = Rotation.from_rotvec(np.outer(om * ts, [0, 0, 1.0])).as_matrix()
    p3, v3 = np.empty((3, n, 3)), np.empty((3, n, 3))
    states_kernel(Rz, b, np.zeros((3, 3)), np.zeros((3, 3)), np.tile([0, 0, om], (3, 1)), p3, v3)
    np.testing.assert_allclose(v3[1], (p3[2] - p3[0]) / (2 * h), rtol=0, atol=1e-7)


def test_a_scatterer_set_keeps_read_only_copies_of_what_it_is_given():
    """The set is frozen and its arrays are read-only copies: the caller's arrays stay writable and unchanged, a
    list is accepted, and exponents without normals (isotropic points) are copied too."""
    import dataclasses

    pos, rcs, lobe = np.zeros((2, 3)), np.ones(2), np.array([1.0, 2.0])
    s = ScattererSet(pos, rcs, lobe_exponent=lobe)
    assert pos.flags.writeable and rcs.flags.writeable and lobe.flags.writeable
    assert s.lobe_exponent is not lobe and not s.lobe_exponent.flags.writeable and not s.aspect_dependent
    assert not s.positions.flags.writeable and not s.rcs.flags.writeable
    pos[0, 0] = 5.0
    assert s.positions[0, 0] == 0.0
    assert ScattererSet(pos, rcs, lobe_exponent=[1.0, 2.0]).lobe_exponent.tolist() == [1.0, 2.0]
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.rcs = rcs
    with pytest.raises(ValueError):
        s.positions[0, 0] = 1.0
