"""Wideband PO facets by range strips (shipsim.em.po_wideband): identities at the carrier, the first moment against
a numerical derivative of the exact triangle integral, and the 1 GHz range profile of a tilted plate against two
independent references (its analytic width along range, and a brute-force sum of tiny facets)."""

import math

import numpy as np
import pytest

from shipsim.constants import C0
from shipsim.em.po import subdivide, triangle_integral
from shipsim.em.po_wideband import strip_nodes

LAM = C0 / 3e9
K = 2 * math.pi / LAM


def _random_facets(n, seed):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        v = rng.normal(size=(3, 3)) * rng.uniform(0.05, 2.0)
        d = rng.normal(size=3)
        out.append((v, d / np.linalg.norm(d)))
    return out


def test_coherent_sum_at_the_carrier_is_the_triangle_integral():
    """sum_i b_i exp(-j k x_i) = I (the hats sum to 1), to 1e-12 of |I| plus 1e-14 of the facet's area (a facet
    many wavelengths long in range has |I| down to 1e-5 of its area: cancellation, not the strips), over random
    facets and directions, incl. a facet nearly normal to the line of sight (one strip) and one exactly normal
    (one path at the centroid)."""
    cases = _random_facets(40, 3)
    v = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.7, 0.0]])
    cases += [(v, np.array([1e-4, 0.0, -1.0]) / math.hypot(1e-4, 1.0)), (v, np.array([0.0, 0.0, -1.0]))]
    nodes = []
    for v, d in cases:
        q = -2 * K * d  # monostatic: q = k (s - k_i), s = -k_i
        c = v.mean(axis=0)
        I = triangle_integral(q, v)
        (x, b), = strip_nodes(q, (v - c)[None], LAM, 0.075)
        s = np.sum(b * np.exp(-1j * K * x))
        area = 0.5 * np.linalg.norm(np.cross(v[1] - v[0], v[2] - v[0]))
        assert abs(s - I) <= 1e-12 * abs(I) + 1e-14 * area, (len(x), abs(s - I) / abs(I))
        nodes.append(len(x))
        # the strips are at most the width: nodes = ceil(extent / w) + 1
        ext = 2 * float(np.ptp((v - c) @ d))
        if ext > 1e-9 * 0.075:
            assert len(x) == math.ceil(ext / 0.075) + 1
            assert np.all(np.diff(x) <= 0.075 + 1e-12)
    assert nodes[-2] == 2 and nodes[-1] == 1 and max(nodes) > 20


def test_first_moment_against_the_derivative_of_the_exact_integral():
    """sum_i b_i x_i exp(-j k x_i) = \\int x exp(-j k x) dS = j dI/dk (central difference of the exact triangle
    integral in k, five points): the hats reproduce linear functions, so the response's slope across the band is exact."""
    for v, d in _random_facets(20, 5):
        c = v.mean(axis=0)
        (x, b), = strip_nodes(-2 * K * d, (v - c)[None], LAM, 0.075)
        h = 2e-3  # the five-point central difference (error ~ h^4 x^5 / 30)

        def I(dk):
            return triangle_integral(-2 * (K + dk) * d, v)
        m1 = 1j * (8 * (I(h) - I(-h)) - (I(2 * h) - I(-2 * h))) / (12 * h)
        got = np.sum(b * x * np.exp(-1j * K * x))
        assert abs(got - m1) <= 1e-6 * abs(m1)


def test_clipped_facet_is_the_emerged_part():
    """Heights cutting the facet: the coherent sum is the integral over the emerged part, computed here by a
    fine subdivision of the whole facet keeping the pieces whose centroid is emerged (an independent route)."""
    v = np.array([[0.0, 0.0, -0.6], [2.0, 0.3, 0.9], [0.4, 1.5, 0.5]])
    d = np.array([0.6, -0.3, -0.74])
    d /= np.linalg.norm(d)
    q = -2 * K * d
    c = v.mean(axis=0)
    (x, b), = strip_nodes(q, (v - c)[None], LAM, 0.075, heights=v[None, :, 2])
    got = np.sum(b * np.exp(-1j * K * x))
    tri, _ = subdivide(v, [[0, 1, 2]], 0.004)
    keep = tri.mean(axis=1)[:, 2] > 0
    ref = np.sum(triangle_integral(q, tri[keep]) * np.exp(1j * (tri[keep].mean(axis=1) - c) @ q))
    assert abs(got - ref) <= 1e-3 * abs(ref)
    (x, b), = strip_nodes(q, (v - c)[None], LAM, 0.075, heights=np.full((1, 3), -1.0))
    assert len(x) == 0


def _plate(a=2.0, b=1.0, tilt_deg=45.0, az_deg=30.0):
    """A 2 m x 1 m plate in z = 0 (two triangles) and the radar's unit propagation direction k_i towards it, at
    ``tilt_deg`` from the plate's normal, azimuth ``az_deg`` from its long side (both sides oblique to range)."""
    v = np.array([[-a / 2, -b / 2, 0], [a / 2, -b / 2, 0], [a / 2, b / 2, 0], [-a / 2, b / 2, 0]])
    t, p = math.radians(tilt_deg), math.radians(az_deg)
    k_i = -np.array([math.sin(t) * math.cos(p), math.sin(t) * math.sin(p), math.cos(t)])
    return v, np.array([[0, 1, 2], [0, 2, 3]]), k_i, (a, b)


def _profile(x, amp, B, nb=240):
    """Range profile [nb] of paths at two-way offsets ``x`` [m] with complex gains ``amp`` (a pulse of bandwidth
    B through shipsim's compressed synthesis; the carrier phase exp(-j k L) is the synthesis's)."""
    from shipsim.radar.echo import synthesize_compressed
    from shipsim.radar.waveform import LFMPulse

    fs = 1.2 * B
    L0 = 10_000.0
    tau0 = (L0 - nb / 2 * C0 / fs) / C0
    return synthesize_compressed(L0 + np.asarray(x)[None], np.asarray(amp, complex)[None], LAM, fs, tau0,
                                 LFMPulse(B, 0.2e-6, fs, "hann"), nb)[0]


def _err_db(got, ref):
    return 10 * math.log10(float(np.sum(np.abs(got - ref) ** 2) / np.sum(np.abs(ref) ** 2)))


def plate_profiles(B=1e9, strip_cells=0.25, tilt_deg=45.0, az_deg=30.0):
    """(strips, analytic, brute force, centroid rule): range profiles [240] of the tilted plate at bandwidth B."""
    v, f, k_i, (a, b) = _plate(tilt_deg=tilt_deg, az_deg=az_deg)
    q = 2 * K * -k_i
    g = 2 * k_i  # two-way offset x = g . r
    tri = v[np.asarray(f)]
    c = tri.mean(axis=1)
    w = strip_cells * C0 / B
    xs, bs = [], []
    for (x, bb), cc in zip(strip_nodes(q, tri - c[:, None], LAM, w), c):
        xs.append(x + g @ cc)
        bs.append(bb)
    strips = _profile(np.concatenate(xs), np.concatenate(bs), B)
    # analytic: the plate's width along range, dA/dx: the density of x = u g1 + v g2 (u, v uniform over the
    # sides) times the area, the convolution of two boxes (a trapezoid), by a fine midpoint rule in x
    g1, g2 = abs(g[0]) * a, abs(g[1]) * b
    lo, hi = -(g1 + g2) / 2, (g1 + g2) / 2
    n = int((hi - lo) / (LAM / 400)) + 1
    xq = lo + (np.arange(n) + 0.5) * (hi - lo) / n
    W = a * b * (np.clip(np.minimum(xq - lo, hi - xq), 0, None).clip(max=min(g1, g2)) / (g1 * g2))
    analytic = _profile(xq, W * (hi - lo) / n, B)
    # brute force: tiny facets, each one path at its centroid's delay with its exact integral
    fine, _ = subdivide(v, f, 0.0035)
    cf = fine.mean(axis=1)
    brute = _profile(cf @ g, triangle_integral(q, fine), B)
    # the centroid rule (edges <= c / (4B)), for comparison
    cr, _ = subdivide(v, f, C0 / (4 * B))
    rule = _profile(cr.mean(axis=1) @ g, triangle_integral(q, cr), B)
    return strips, analytic, brute, rule


@pytest.mark.parametrize("tilt_deg,az_deg", [(45.0, 30.0), (30.0, 60.0), (60.0, 10.0)])
def test_tilted_plate_range_profile_at_1ghz(tilt_deg, az_deg):
    """The 1 GHz range profile of a 2 m x 1 m plate 30-60 deg off its normal (edge-dominated): the strips
    (strip_cells 0.25: w = c / (4B) of two-way length) against the analytic width-along-range profile and a
    brute-force sum of 3.5 mm facets each at its own delay. Measured: references -77..-90 dB apart, strips
    -28..-32 dB, the centroid rule's c / (4B) facets -19..+6 dB (docs/models.md, section 8)."""
    strips, analytic, brute, rule = plate_profiles(1e9, 0.25, tilt_deg, az_deg)
    e_ref = _err_db(brute, analytic)
    e_strips = _err_db(strips, analytic)
    e_rule = _err_db(rule, analytic)
    print(tilt_deg, az_deg, e_ref, e_strips, e_rule, _err_db(strips, brute))
    assert e_ref < -40
    assert e_strips < -25
    assert e_rule > e_strips + 5


# -- through the po backend -------------------------------------------------------------------------------------
def _backend(tmp_path, mesh, name, **po_opts):
    import warnings

    from shipsim import config
    from shipsim.backends.base import BackendContext
    from shipsim.backends.po import PoBackend
    from shipsim.pipeline.build import build_radar, build_sea_surface
    from shipsim.ship.mesh import write_ply
    from shipsim.ship.scatterers import ScattererSet

    path = tmp_path / f"{name}.ply"
    write_ply(path, *mesh)
    cfg = config.validate({"backend": "po", "sea": {"reflect": False},
                           "radar": {"bandwidth_hz": 1e9, "sampling_rate_hz": 1.2e9, "pulse_width_s": 0.2e-6},
                           "po": po_opts})
    radar = build_radar(cfg.radar)
    ctx = BackendContext(radar=radar, scatterers=ScattererSet(np.array([[0.0, 0.0, 1.0]]), np.array([1.0])),
                         sea=build_sea_surface(cfg.sea, radar.carrier), hull_mesh=str(path), options=cfg.po)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # an open mesh (one plate): a notice
        return PoBackend(ctx), radar


def _block(ref, R):
    from shipsim.backends.base import PoseBlock

    ref = np.asarray(ref, float)[None]
    pos = ref[:, None, :] + np.einsum("pij,nj->pni", R[None], np.array([[0.0, 0.0, 1.0]]))
    return PoseBlock(np.zeros(1), pos, np.zeros_like(pos), ref, np.zeros((1, 3)), R[None], np.zeros((1, 3)))


def test_backend_range_strips_against_its_fine_centroid_facets(tmp_path):
    """The po backend with facet_response range_strips (a 1 m x 0.5 m plate, one 1.5 m facet pair, 1 GHz) against
    the same backend's centroid facets of 5 mm (each at its own delay): the 1 GHz range profile to -30 dB, and the
    coherent sum at the carrier equal to the unsubdivided centroid facets' (the same two triangles) to 1e-12 and
    the float64 rounding of the lengths."""
    from shipsim.radar.echo import synthesize_compressed
    from shipsim.ship.kinematics import rotation_matrices

    v = np.array([[0, -0.5, 0.5], [0, 0.5, 0.5], [0, 0.5, 1.0], [0, -0.5, 1.0]], float)  # normal +x
    mesh = (v, np.array([[0, 1, 2], [0, 2, 3]]))
    # the plate turned 40 deg in yaw and 25 deg in pitch from facing the radar (at the origin, the plate on +x)
    R = rotation_matrices(np.zeros(1), np.array([math.radians(25.0)]), np.array([math.radians(140.0)]))[0]
    ref = [5000.0, 0.0, 0.0]
    strips, radar = _backend(tmp_path, mesh, "s", facet_response="range_strips", max_facet_m=5.0)
    one, _ = _backend(tmp_path, mesh, "c", facet_response="centroid", max_facet_m=5.0)
    fine, _ = _backend(tmp_path, mesh, "f", facet_response="centroid", max_facet_m=0.005)
    assert strips.num_facets == 2 and fine.num_facets > 20_000
    pts, pt1, ptf = (b.paths(_block(ref, R)) for b in (strips, one, fine))
    assert pts.gain.shape[1] > 20  # the two facets' nodes
    k = 2 * math.pi / radar.wavelength

    def carrier(pt):
        return np.sum(pt.gain[0] * np.exp(-1j * k * pt.length[0]))
    # to 1e-12, plus the rounding of 10 km lengths in float64 (k L eps per path: 1e-10 rad; the oblique plate's sum
    # is ~1e-3 of its paths' gains)
    tol = 1e-12 * abs(carrier(pt1)) + k * 1e4 * 2.2e-16 * np.sum(np.abs(pts.gain[0]))
    assert abs(carrier(pts) - carrier(pt1)) <= tol

    def profile(pt):
        L0 = float(np.nanmean(pt.length[0]))
        nb = 200
        tau0 = (L0 - nb / 2 * C0 / radar.fs) / C0
        return synthesize_compressed(pt.length, pt.gain, radar.wavelength, radar.fs, tau0, radar.pulse, nb)[0]
    ref_p = profile(ptf)
    assert _err_db(profile(pts), ref_p) < -30
    assert _err_db(profile(pt1), ref_p) > -10  # two centroid paths: the plate's range extent is lost


def test_backend_range_strips_in_waves_keep_the_emerged_part(tmp_path):
    """In waves (a sea surface at z = 0.7 m cutting the plate, which spans 0.5-1.0 m) the strips integrate the same
    emerged part as the centroid facets' clipped integral: equal coherent sums at the carrier (same facets), and
    that sum is not the unclipped plate's."""
    import dataclasses

    from shipsim.ship.kinematics import rotation_matrices

    class Level:
        def elevation(self, x, y):
            return np.full(np.shape(x), 0.7)

    v = np.array([[0, -0.5, 0.5], [0, 0.5, 0.5], [0, 0.5, 1.0], [0, -0.5, 1.0]], float)
    mesh = (v, np.array([[0, 1, 2], [0, 2, 3]]))
    R = rotation_matrices(np.zeros(1), np.zeros(1), np.array([math.radians(150.0)]))[0]
    strips, radar = _backend(tmp_path, mesh, "s", facet_response="range_strips", max_facet_m=5.0)
    one, _ = _backend(tmp_path, mesh, "c", facet_response="centroid", max_facet_m=5.0)
    calm = _block([5000.0, 0.0, 0.0], R)
    wavy = dataclasses.replace(calm, sea_surface=Level())
    k = 2 * math.pi / radar.wavelength

    def carrier(pt):
        return np.sum(pt.gain[0] * np.exp(-1j * k * pt.length[0]))
    ps, pc = strips.paths(wavy), one.paths(wavy)
    tol = 1e-12 * abs(carrier(pc)) + k * 1e4 * 2.2e-16 * np.sum(np.abs(ps.gain[0]))
    assert abs(carrier(ps) - carrier(pc)) <= tol
    assert abs(carrier(pc) - carrier(one.paths(calm))) > 0.1 * abs(carrier(pc))


def test_tent_route_equals_the_polygon_route():
    """A whole facet's nodes by its width along range (the tent, 1-D closed forms) equal those of the polygon route
    (the strips clipped as polygons and integrated as fans of exact triangle integrals): same nodes, integrals to
    1e-8 of their sum of magnitudes (the split between nodes 1e-10 m apart, at near-normal incidence, is the
    ill-conditioned part), over random facets, strip widths and near-normal directions."""
    from shipsim.em.po_wideband import facet_nodes

    rng = np.random.default_rng(2)
    for t in range(600):
        off = rng.normal(size=(3, 3)) * rng.uniform(0.001, 1.5)
        off -= off.mean(axis=0)
        d = rng.normal(size=3)
        if t % 5 == 0:  # near the facet's normal
            d = np.cross(off[1] - off[0], off[2] - off[0]) / np.linalg.norm(np.cross(off[1] - off[0], off[2] - off[0]))
            d = d + rng.normal(size=3) * 10 ** rng.uniform(-8, -1)
        d /= np.linalg.norm(d)
        ph = -2 * K * off @ d
        area = 0.5 * np.linalg.norm(np.cross(off[1] - off[0], off[2] - off[0]))
        w = rng.uniform(0.02, 0.3)
        got = []
        for tent in (True, False):
            x, b = np.zeros(200), np.zeros(200, complex)
            n = facet_nodes(ph[0], ph[1], ph[2], 1.0, 1.0, 1.0, area, K, w, 150, x, b, tent)
            got.append((x[:n], b[:n]))
        (x1, b1), (x2, b2) = got
        assert len(x1) == len(x2)
        assert np.allclose(x1, x2, rtol=0, atol=1e-12)
        assert np.max(np.abs(b1 - b2)) <= 1e-8 * np.sum(np.abs(b2))
