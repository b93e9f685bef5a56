"""Physical optics of the hull mesh (issue 11): the triangle integral, closed-form RCS, the hull-sea dihedral,
shadowing by Mitsuba ray casts, bad meshes, the re-cast schedule and the po backend through the pipeline."""

import math
import warnings

import numpy as np
import pytest

from shipsim import config, scenario
from shipsim.backends.base import BackendContext, PoseBlock, SeaSurface, angular_velocity_of, apply_rules
from shipsim.em import po
from shipsim.errors import ConfigError
from shipsim.ship.mesh import write_ply

LAM = 0.1


def _mitsuba_ok():
    try:
        from shipsim.rt.llvm import init_mitsuba

        init_mitsuba(sionna=False)
        return True
    except Exception:  # noqa: BLE001
        return False


needs_mitsuba = pytest.mark.skipif(not _mitsuba_ok(), reason="Mitsuba (the rt extra) not installed")


# -- shapes ---------------------------------------------------------------------------------------------------
def plate_x(a, b=None, x=0.0):
    """Square (a x b) plate in the plane x = const, normal +x, centred on the axis: (vertices, faces)."""
    b = a if b is None else b
    v = np.array([[x, -a / 2, -b / 2], [x, a / 2, -b / 2], [x, a / 2, b / 2], [x, -a / 2, b / 2]], float)
    return v, np.array([[0, 1, 2], [0, 2, 3]])


def box(lo, hi):
    from shipsim.ship.hull import box as _box

    return _box(lo, hi)


def icosphere(level, a=1.0):
    t = (1 + 5**0.5) / 2
    v = np.array([[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t], [0, -1, -t], [0, 1, -t],
                  [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]], float)
    f = np.array([[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4], [11, 10, 2],
                  [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5],
                  [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]])
    v /= np.linalg.norm(v, axis=1)[:, None]
    for _ in range(level):
        cache, vl, nf = {}, list(v), []

        def mid(i, j):
            k = (min(i, j), max(i, j))
            if k not in cache:
                m = (vl[i] + vl[j]) / 2
                vl.append(m / np.linalg.norm(m))
                cache[k] = len(vl) - 1
            return cache[k]

        for a_, b_, c_ in f:
            ab, bc, ca = mid(a_, b_), mid(b_, c_), mid(c_, a_)
            nf += [[a_, ab, ca], [b_, bc, ab], [c_, ca, bc], [ab, bc, ca]]
        v, f = np.array(vl), np.array(nf)
    return v * a, f


def cylinder(a, L, N):
    ang = np.arange(N) * 2 * np.pi / N
    ring = np.stack([a * np.cos(ang), a * np.sin(ang)], 1)
    v = np.concatenate([np.c_[ring, np.full(N, -L / 2)], np.c_[ring, np.full(N, L / 2)], [[0, 0, -L / 2],
                                                                                       [0, 0, L / 2]]])
    f = []
    for i in range(N):
        j = (i + 1) % N
        f += [[i, j, N + j], [i, N + j, N + i], [2 * N, j, i], [2 * N + 1, N + i, N + j]]
    return v, np.array(f)


def db(x):
    return 10 * np.log10(x)


# -- the triangle integral ------------------------------------------------------------------------------------
def _quadrature(q, tri, n=160):
    """Brute force: Gauss-Legendre on the unit square mapped onto the triangle (Duffy), n x n nodes."""
    x, w = np.polynomial.legendre.leggauss(n)
    x, w = 0.5 * (x + 1), 0.5 * w
    U, V = np.meshgrid(x, x, indexing="ij")
    W = np.outer(w, w)
    # r = v0 + u e1 + (1 - u) v e2 ... Duffy: (s, t) -> (s, s t), Jacobian s
    s, t = U, V
    uu, vv = s * (1 - t), s * t
    c = tri.mean(axis=0)
    r = tri[0] + uu[..., None] * (tri[1] - tri[0]) + vv[..., None] * (tri[2] - tri[0])
    jac = np.linalg.norm(np.cross(tri[1] - tri[0], tri[2] - tri[0]))
    return np.sum(W * s * np.exp(1j * ((r - c) @ q))) * jac


def test_triangle_integral_matches_quadrature():
    rng = np.random.default_rng(3)
    for _ in range(25):
        tri = rng.normal(size=(3, 3))
        q = rng.normal(size=3) * rng.choice([0.1, 3.0, 20.0])
        got = po.triangle_integral(q, tri)
        want = _quadrature(q, tri)
        assert abs(got - want) <= 1e-11 * abs(0.5 * np.linalg.norm(np.cross(tri[1] - tri[0], tri[2] - tri[0])))


def test_triangle_integral_degenerate_phases():
    tri = np.array([[0.0, 0, 0], [1.0, 0, 0], [0.0, 2.0, 0]])
    area = 1.0
    assert po.triangle_integral(np.zeros(3), tri) == pytest.approx(area, abs=1e-15)  # q = 0
    assert po.triangle_integral(np.array([0, 0, 7.0]), tri) == pytest.approx(area, abs=1e-14)  # q along n
    for q in (np.array([0.0, 5.0, 0.0]), np.array([3.0, 0.0, 0.0]), np.array([2.0, 1.0, 0.0])):  # q normal to an edge
        assert abs(po.triangle_integral(q, tri) - _quadrature(q, tri)) < 1e-12
    # continuity across the series threshold and through nearly equal phases
    for scale in (1e-9, 1e-4, 0.9e-2 / 2, 1.1e-2 / 2, 1e-1):
        q = np.array([1.0, 0.3, 0.2]) * scale
        assert abs(po.triangle_integral(q, tri) - _quadrature(q, tri, 40)) < 1e-13
    for eps in (0.0, 1e-12, 1e-8, 1e-5):  # two phases equal to eps, the third far
        q = np.array([20.0, 0.0, 0.0]) + np.array([0.0, eps, 0.0])
        assert abs(po.triangle_integral(q, tri) - _quadrature(q, tri)) < 1e-12


# -- closed-form RCS ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("max_edge", [None, 0.13])
def test_square_plate_broadside_and_sinc_pattern(max_edge):
    """sigma = 4 pi A^2 / lambda^2 cos^2(theta) sinc^2(k a sin theta): broadside within 0.1 dB, the pattern within
    0.5 dB down to the third sidelobe (away from the nulls), in both principal planes and polarisations."""
    a = 1.0
    v, f = plate_x(a)
    k = 2 * math.pi / LAM
    peak = 4 * math.pi * a**4 / LAM**2
    assert abs(db(po.mesh_rcs(v, f, [-1, 0, 0], [1, 0, 0], LAM, max_edge=max_edge)[0] / peak)) < 0.1
    # up to just past the third sidelobe: k a sin(theta) = 3.5 pi
    th = np.linspace(1e-4, math.asin(3.6 * math.pi / (k * a)), 400)
    x = k * a * np.sin(th)
    want = peak * np.cos(th) ** 2 * (np.sin(x) / x) ** 2
    keep = np.abs(np.sin(x)) > 0.2  # dB is meaningless at the nulls
    for plane in ("y", "z"):
        u = np.stack([np.cos(th), np.sin(th) if plane == "y" else 0 * th, np.sin(th) if plane == "z" else 0 * th], 1)
        for pol in ("V", "H"):
            got = po.mesh_rcs(v, f, -u, u, LAM, pol, max_edge=max_edge)
            assert np.max(np.abs(db(got[keep] / want[keep]))) < 0.5
            assert np.max(np.abs(db(got[keep] / want[keep]))) < 1e-6  # PO of a plate is this formula


def test_faceted_sphere_converges_to_pi_a2():
    rng = np.random.default_rng(1)
    d = rng.normal(size=(8, 3))
    d /= np.linalg.norm(d, axis=1)[:, None]
    errs = []
    for level in (3, 4, 5):
        v, f = icosphere(level, 1.0)
        s = po.mesh_rcs(v, f, -d, d, LAM)
        errs.append(np.max(np.abs(db(s / math.pi))))
    assert errs[0] > errs[1] > errs[2] and errs[2] < 0.05, errs


def test_cylinder_broadside():
    a, L = 0.5, 2.0
    v, f = cylinder(a, L, 720)
    u = np.array([math.cos(0.001), math.sin(0.001), 0.0])
    s = po.mesh_rcs(v, f, -u, u, LAM)[0]
    assert abs(db(s / (2 * math.pi * a * L**2 / LAM))) < 0.1


def test_scattering_amplitude_convention_and_fresnel_limit():
    """|S|^2 = sigma, S = j sqrt(4 pi) A / lambda broadside; a fresnel hull of huge permittivity is PEC."""
    v, f = plate_x(1.0)
    c, n, a, off = po.facets(v, f)
    S = po.scattering_amplitude([-1, 0, 0], [1, 0, 0], n, off, a, LAM).sum()
    assert S == pytest.approx(1j * math.sqrt(4 * math.pi) * 1.0 / LAM, rel=1e-12)
    ki = np.array([-math.cos(0.3), 0.0, -math.sin(0.3)])
    for pol in ("V", "H"):
        pec = po.scattering_amplitude(ki, -ki, n, off, a, LAM, pol)
        big = po.scattering_amplitude(ki, -ki, n, off, a, LAM, pol, "fresnel", complex(1e10, -1e10))
        np.testing.assert_allclose(big, pec, rtol=1e-4)
        # a dielectric at normal incidence: |Gamma| = (sqrt(eps) - 1) / (sqrt(eps) + 1)
        d = po.scattering_amplitude([-1, 0, 0], [1, 0, 0], n, off, a, LAM, pol, "fresnel", 4.0 + 0j).sum()
        assert abs(d) / abs(S) == pytest.approx(1 / 3, rel=1e-9)


def test_subdivision_rule():
    v, f = plate_x(3.0, 1.0)
    tri, parent = po.subdivide(v, f, 0.4)
    e = np.linalg.norm(tri - np.roll(tri, 1, axis=1), axis=2)
    assert e.max() <= 0.4 and set(parent) == {0, 1}
    c, n, a, _ = po.facets(tri.reshape(-1, 3), np.arange(3 * len(tri)).reshape(-1, 3))
    assert a.sum() == pytest.approx(3.0, rel=1e-12) and np.allclose(n, [1, 0, 0])
    assert po.default_max_edge(100e6) == pytest.approx(0.7494811, rel=1e-6)


# -- the backend: geometry helpers ----------------------------------------------------------------------------
def _context(tmp_path, mesh, reflect=False, eps=None, height=20.0, pol="V", **opts):
    from shipsim.pipeline.build import build_radar, build_sea_surface
    from shipsim.ship.scatterers import ScattererSet

    path = tmp_path / "hull.ply"
    write_ply(path, *mesh)
    cfg = config.validate({"backend": "po", "sea": {"reflect": reflect}, "radar": {"height_m": height},
                           "po": opts})
    radar = build_radar(cfg.radar)
    sea = build_sea_surface(cfg.sea, radar.carrier)
    if eps is not None:
        sea = SeaSurface(reflect=reflect, permittivity=eps, polarization=pol)
    scat = ScattererSet(np.array([[0.0, 0.0, 1.0], [5.0, 0.0, 1.0]]), np.array([1.0, 1.0]))
    return BackendContext(radar=radar, scatterers=scat, sea=sea, hull_mesh=str(path), options=cfg.po), radar


def _block(ref, R=None, n=1, scat=None, vref=None, w=None):
    ref = np.broadcast_to(np.asarray(ref, float), (n, 3)).copy()
    R = np.broadcast_to(np.eye(3) if R is None else R, (n, 3, 3)).copy()
    pts = np.array([[0.0, 0.0, 1.0], [5.0, 0.0, 1.0]]) if scat is None else scat
    pos = ref[:, None, :] + np.einsum("pij,nj->pni", R, pts)
    vref = np.zeros((n, 3)) if vref is None else np.broadcast_to(vref, (n, 3)).copy()
    wv = np.zeros((n, 3)) if w is None else np.broadcast_to(w, (n, 3)).copy()
    vel = vref[:, None, :] + np.cross(wv[:, None, :], pos - ref[:, None, :])
    return PoseBlock(np.arange(n) / 500.0, pos, vel, ref, vref, R, None if w is None else wv)


def _rcs_of(pt, radar, r_in, r_out, cols=None):
    """Equivalent RCS of the coherent sum of a path table's columns at pulse 0, with the propagation phases,
    normalised by the radar equation at the given leg lengths."""
    g = pt.gain[0] if cols is None else pt.gain[0, cols]
    L = pt.length[0] if cols is None else pt.length[0, cols]
    tot = np.sum(g * np.exp(-2j * math.pi * L / radar.wavelength))
    return abs(tot * (4 * math.pi) ** 1.5 * r_in * r_out / radar.wavelength) ** 2


# -- the backend: closed forms through the paths --------------------------------------------------------------
@needs_mitsuba
def test_backend_plate_broadside_radar_equation(tmp_path):
    from shipsim.backends.po import PoBackend

    R0 = 5000.0
    mesh = box((-0.005, -0.5, 0.5), (0.005, 0.5, 1.5))  # a 1 m x 1 m plate (thin closed box) facing -x
    ctx, radar = _context(tmp_path, mesh, height=1.0, max_facet_m=0.3)
    be = PoBackend(ctx)
    pt = be.paths(_block([R0, 0, 0]))
    rng = math.dist((R0, 0, 1.0), radar.position)
    sig = _rcs_of(pt, radar, rng, rng)
    assert abs(db(sig / (4 * math.pi / radar.wavelength**2))) < 0.1  # 4 pi A^2 / lambda^2, A = 1
    lit = pt.gain[0] != 0
    assert np.all(be.nB[pt.facet[lit]] @ np.array([-1.0, 0, 0]) > 0.99)  # the front face only
    assert np.all(pt.scatterer == -1) and pt.kind.max() == 0


@needs_mitsuba
@pytest.mark.parametrize("elev_deg", [10.0, 30.0, 45.0])
def test_hull_sea_dihedral_image_theory(tmp_path, elev_deg):
    """A plate a x b standing on a perfectly conducting plane, radar at elevation theta: the two single-bounce
    paths (plate-sea and sea-plate) add to the image-theory dihedral 16 pi a^2 b^2 cos^2(theta) / lambda^2 --
    8 pi a^2 b^2 / lambda^2 at 45 deg, the dihedral corner reflector's value -- within 0.2 dB."""
    from shipsim.backends.po import PoBackend

    a, b = 1.0, 0.8
    R0 = 2000.0
    h = R0 * math.tan(math.radians(elev_deg))
    mesh = box((-0.005, -a / 2, 0.0), (0.005, a / 2, b))
    for pol in ("V", "H"):
        ctx, radar = _context(tmp_path, mesh, reflect=True, eps=complex(1e12, -1e12), height=h, pol=pol,
                              max_facet_m=0.2)
        be = PoBackend(ctx)
        pt = be.paths(_block([R0, 0, 0]))
        c = np.array([R0 - 0.005, 0.0, b / 2])
        r1, r2 = math.dist(c, radar.position), math.dist(c, (0, 0, -h))
        pair = (pt.kind == 1) | (pt.kind == 2)
        sig = _rcs_of(pt, radar, r1, r2, pair)
        want = 16 * math.pi * a**2 * b**2 * math.cos(math.radians(elev_deg)) ** 2 / radar.wavelength**2
        assert abs(db(sig / want)) < 0.2, (pol, db(sig / want))
        # both bounce paths carry the sea's Gamma once; the direct path is far off the plate's specular lobe
        assert _rcs_of(pt, radar, r1, r1, pt.kind == 0) < 1e-2 * want


# -- shadowing ------------------------------------------------------------------------------------------------
@needs_mitsuba
def test_shadowing_hidden_plate_and_box_face_on(tmp_path):
    from shipsim.backends.po import PoBackend
    from shipsim.ship.hull import combine

    R0 = 5000.0
    big = box((-1.0, -2.0, 0.5), (-0.99, 2.0, 4.5))  # 4 m x 4 m screen nearer the radar
    small = box((1.0, -0.5, 2.0), (1.01, 0.5, 3.0))  # 1 m x 1 m plate behind it
    ctx, radar = _context(tmp_path, combine([big, small]), height=2.5, max_facet_m=0.5)
    be = PoBackend(ctx)
    pt = be.paths(_block([R0, 0, 0]))
    on = pt.facet[np.any(pt.gain != 0, axis=0)]
    assert np.all(be.cB[on, 0] < 0)  # nothing of the hidden plate
    # alone, the small plate is seen
    ctx2, _ = _context(tmp_path, small, height=2.5, max_facet_m=0.5)
    pt2 = PoBackend(ctx2).paths(_block([R0, 0, 0]))
    assert np.count_nonzero(pt2.gain) > 0
    # a box seen face-on shows one face: every lit facet faces the radar, and the return is that face's
    bx = box((-1.0, -1.0, 0.5), (1.0, 1.0, 2.5))
    ctx3, radar3 = _context(tmp_path, bx, height=1.5, max_facet_m=0.5)
    be3 = PoBackend(ctx3)
    pt3 = be3.paths(_block([R0, 0, 0]))
    lit = np.any(pt3.gain != 0, axis=0)
    assert np.all(be3.nB[pt3.facet[lit], 0] < -0.99)
    rng = math.dist((R0 - 1, 0, 1.5), radar3.position)
    assert abs(db(_rcs_of(pt3, radar3, rng, rng) / (4 * math.pi * 16 / radar3.wavelength**2))) < 0.1


# -- kinematics -----------------------------------------------------------------------------------------------
def test_angular_velocity_recovered_from_points():
    from shipsim.ship.kinematics import rotation_matrices

    R = rotation_matrices(np.array([0.05]), np.array([-0.02]), np.array([0.7]))
    w = np.array([[0.03, -0.02, 0.01]])
    blk = _block([100.0, 5.0, 0.1], R, 1, scat=np.array([[0, 0, 1.0], [5, 0, 1], [0, 3, 0], [-4, 1, 2]]),
                 vref=[1.0, 0.5, 0.0], w=w)
    blk2 = PoseBlock(blk.t, blk.positions, blk.velocities, blk.reference, blk.reference_velocity, blk.rotation)
    np.testing.assert_allclose(angular_velocity_of(blk2), w, atol=1e-14)


@needs_mitsuba
def test_facet_doppler_is_rigid_body_velocity(tmp_path):
    """Doppler of each path: -(u_in + u_out) . (v_ref + omega x r) / lambda, checked against a finite difference
    of the path lengths."""
    from shipsim.backends.po import PoBackend
    from shipsim.ship.kinematics import angular_velocity, rotation_matrices

    ctx, radar = _context(tmp_path, box((-3, -1, -0.5), (3, 1, 2.0)), reflect=True, max_facet_m=0.7)
    be = PoBackend(ctx)
    rates = np.array([0.02, -0.03, 0.01])  # roll, pitch, yaw rates about the pose roll = pitch = 0, yaw = 0.6
    w = angular_velocity(np.zeros(1), np.zeros(1), np.full(1, 0.6), *rates[:, None])[0]
    vref = np.array([1.5, -0.7, 0.2])
    dt = 1e-4
    out = []
    for s in (-1, 0, 1):
        th = rates * s * dt
        R = rotation_matrices(np.array([th[0]]), np.array([th[1]]), np.array([0.6 + th[2]]))
        out.append(be.paths(_block(np.array([3000.0, 200, 0.3]) + vref * s * dt, R[0], 1, vref=vref, w=w)))
    # the same columns on the three poses
    keys = [dict(zip(zip(p.facet, p.kind), range(p.num_paths))) for p in out]
    common = [k for k in keys[1] if k in keys[0] and k in keys[2] and out[1].gain[0, keys[1][k]] != 0]
    assert len(common) > 50
    i0, i1, i2 = ([kk[k] for k in common] for kk in keys)
    dL = (out[2].length[0, i2] - out[0].length[0, i0]) / (2 * dt)
    # small-angle rotation composition: omega x r is exact to O(dt) in the finite difference
    np.testing.assert_allclose(out[1].doppler[0, i1], -dL / radar.wavelength, atol=2e-3 * np.abs(dL).max() /
                               radar.wavelength + 1e-6)


# -- bad meshes -----------------------------------------------------------------------------------------------
def _validate_with_hull(tmp_path, v, f, name="hull.ply"):
    from shipsim.pipeline.build import plan

    path = tmp_path / name
    write_ply(path, v, f)
    cfg = config.validate({"backend": "po", "ship": {"hull_mesh": str(path), "rao": "closed_form"},
                           "duration_s": 0.1})
    return plan(cfg), path


def test_bad_meshes_are_named(tmp_path):
    v, f = box((-20, -4, -2), (20, 4, 3))
    # wrong units: a 40 km ship (millimetres)
    with pytest.raises(ConfigError, match=r"hull\.ply: the hull is 4e\+04 m long.*metres \(millimetres\?\)"):
        _validate_with_hull(tmp_path, v * 1000, f)
    # inverted faces: one face flipped, or all (inward normals)
    g = f.copy()
    g[3] = g[3, ::-1]
    with pytest.raises(ConfigError, match=r"hull\.ply: inverted face"):
        _validate_with_hull(tmp_path, v, g)
    with pytest.raises(ConfigError, match=r"hull\.ply: inverted faces: the normals point inwards"):
        _validate_with_hull(tmp_path, v, f[:, ::-1])
    # not closed, degenerate faces: one-line notices (warnings of the run) naming the file
    msgs = _validate_with_hull(tmp_path, v, f[:-1], "open.ply")[0].notices
    msgs += _validate_with_hull(tmp_path, np.vstack([v, v[:1]]), np.vstack([f, [[0, 1, 8]]]), "degen.ply")[0].notices
    assert any("open.ply: the mesh is not closed" in m for m in msgs), msgs
    assert any("degen.ply: 1 degenerate face(s)" in m for m in msgs), msgs
    assert all("\n" not in m for m in msgs)


# -- the re-cast schedule -------------------------------------------------------------------------------------
def test_direction_plan():
    from shipsim.backends.retrace import direction_plan

    n = 100
    ang = np.radians(0.03) * np.arange(n)  # turning 0.03 deg per pulse
    d = np.stack([np.cos(ang), np.sin(ang), 0 * ang], 1)[:, None, :]
    plan = direction_plan(d, math.radians(0.1), 1000)
    assert plan[0] and list(np.diff(np.nonzero(plan)[0]))[:3] == [4, 4, 4]
    assert direction_plan(d, 0.0, 10).all()
    assert list(np.nonzero(direction_plan(np.repeat(d[:1], n, 0), 1.0, 30))[0]) == [0, 30, 60, 90]


@needs_mitsuba
def test_recast_error_against_every_pulse():
    """The re-used visibility (po.recast_deg 0.01, the default) against casting every pulse: the echo differs
    by less than -30 dB."""
    base = {"backend": "po", "duration_s": 0.6, "seed": 2, "sea": {"reflect": True}, "radar": {"noise": False},
            "outputs": {"range_doppler": False}}
    ref = scenario.run(config.validate({**base, "po": {"recast_deg": 0.0}})).cases[0].echo
    got = scenario.run(config.validate(base)).cases[0].echo
    err = db(np.sum(np.abs(got - ref) ** 2) / np.sum(np.abs(ref) ** 2))
    assert err < -30, err


# -- through the pipeline -------------------------------------------------------------------------------------
@needs_mitsuba
def test_po_run_doppler_and_envelope_against_free_space():
    """The mesh ship's slow-time spectrum lies inside the free-space points' micro-Doppler envelope (the same
    sea, seed and radar), and the reported per-scatterer Doppler is the free-space one."""
    base = {"duration_s": 1.0, "seed": 1, "radar": {"noise": False}, "outputs": {"range_doppler": False}}
    fs = scenario.run(config.validate({**base, "backend": "free_space"}))
    pm = scenario.run(config.validate({**base, "backend": "po"}))
    # the mesh reports the point set's Doppler on every pulse; free space leaves it NaN where a point's lobe
    # faces away (its gain is 0): equal wherever free space has it
    seen = np.isfinite(fs.cases[0].doppler) & np.isfinite(pm.cases[0].doppler)
    assert 0.2 < seen.mean() < 1.0
    np.testing.assert_allclose(pm.cases[0].doppler[seen], fs.cases[0].doppler[seen], rtol=1e-12, atol=1e-9)
    x = pm.cases[0].echo.sum(axis=1)
    spec = np.abs(np.fft.fftshift(np.fft.fft(x * np.hanning(x.size)))) ** 2
    f = np.fft.fftshift(np.fft.fftfreq(x.size, 1 / 500.0))
    dop = fs.cases[0].doppler
    lo, hi = np.nanmin(dop) - 2.0, np.nanmax(dop) + 2.0  # +- the 1 s record's resolution
    inside = (f >= lo) & (f <= hi)
    # binary visibility (shadow edges, facets crossing the waterline by their centroid) leaves a broadband
    # floor of a few per cent outside the envelope
    assert spec[inside].sum() > 0.95 * spec.sum()


def test_config_section_and_docs():
    cfg = config.validate({"backend": "po", "po": {"recast_deg": 0.5, "material": "fresnel"}})
    assert cfg.po.recast_deg == 0.5 and cfg.po.material == "fresnel" and cfg.po.max_facet_m is None
    with pytest.raises(ConfigError, match=r"po.material: must be one of \['pec', 'fresnel'\]"):
        config.validate({"po": {"material": "wood"}})
    with pytest.raises(ConfigError, match=r"po.recast_deg: must be >= 0"):
        config.validate({"po": {"recast_deg": -1}})
    from shipsim.resources import example_path

    assert config.load(example_path("paper_sea_state_4_mesh")).backend == "po"


def test_default_hull_rcs_converges_with_facet_subdivision():
    """RCS of the default hull (the PO backend at rest, shadowing included) against the facet size: the
    specular lobes (the LCU's flat sides at the beams) agree within 0.2 dB between the default 0.75 m facets and
    0.375 m; the coarse 3 m facets are further off there. (Off-specular -- the raked bow ramp and stern gate
    return 25 dB below the beams -- the binary per-facet visibility makes the low levels move by a dB or more:
    stated in docs/models.md.)"""
    from studies.mesh import rcs_vs_aspect

    b = np.array([90.0, 270.0])
    fine = 10 * np.log10(rcs_vs_aspect(b, max_facet_m=0.375)[1])
    dflt = 10 * np.log10(rcs_vs_aspect(b)[1])
    coarse = 10 * np.log10(rcs_vs_aspect(b, max_facet_m=3.0)[1])
    assert np.max(np.abs(dflt - fine)) < 0.2
    assert np.max(np.abs(coarse - fine)) > np.max(np.abs(dflt - fine))  # the test can tell a coarse mesh
    assert np.all(fine > 55.0)  # the flat sides and bulwarks: tens of dBsm at S band
