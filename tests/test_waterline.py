"""The waterline is where the sea is: wet/dry against the run's own wave field, a taper instead of on/off switching,
PO facets clipped at the local surface, and the still sea unchanged (docs/models.md "Waterline")."""

import math

import numpy as np
import pytest
import yaml

from shipsim import config
from shipsim.backends import base
from shipsim.pipeline import build
from shipsim.pipeline import simulate as simulate_mod
from shipsim.pipeline.run import run

SS4 = "configs/paper_sea_state_4.yaml"


def _points(folder):
    """The test's own point set (CSV, body frame), independent of the ship model: a 39 m x 8.8 m hull with 52
    isotropic points along both sides 0.15 and 0.45 m above the calm waterline and the four chine corners on it
    (10 m^2 each, as the LCU's ramp and chine features), 14 sheer-line points at 2.4 m (1 m^2) and a mast top at
    10.4 m (1 m^2)."""
    rows = [(x, y, z, 10.0) for x in np.arange(-18.0, 18.1, 3.0) for y in (-4.4, 4.4) for z in (0.15, 0.45)]
    rows += [(x, y, 0.0, 10.0) for x in (-19.5, 19.5) for y in (-4.4, 4.4)]
    rows += [(x, y, 2.4, 1.0) for x in np.arange(-18.0, 18.1, 6.0) for y in (-4.4, 4.4)]
    rows += [(-12.0, -2.0, 10.4, 1.0)]
    path = folder / "waterline_points.csv"
    (folder / "under_water.csv").write_text("x_m,y_m,z_m,rcs_m2\n0,0,-50,1\n")  # the noise-only run
    path.write_text("x_m,y_m,z_m,rcs_m2\n" + "".join(f"{x:g},{y:g},{z:g},{r:g}\n" for x, y, z, r in rows))
    return path


@pytest.fixture(scope="module")
def points(tmp_path_factory):
    return _points(tmp_path_factory.mktemp("waterline"))


def _cfg(points, path=SS4, **sea):
    d = yaml.safe_load(open(path))
    d["cases"] = d["cases"][:1]  # 'all': heave, roll, pitch, yaw
    d["ship"]["scatterers"] = str(points)
    if sea:
        d["sea"].pop("sea_state", None)
        d["sea"].update(sea)
    return config.validate(d)


def _today_point_rules(paths, block, scatterers, radar_position, sea=None):
    """The rule before the waterline followed the sea (git 11885d0, shipsim/backends/base.py _point_rules): the aspect
    lobe, then every point below the calm plane z = 0 switched off."""
    rp = np.asarray(radar_position, float)
    idx = np.asarray(paths.scatterer)
    if scatterers.aspect_dependent:
        vin = rp if paths.source_in is None else paths.source_in
        vout = rp if paths.source_out is None else paths.source_out
        paths.gain = paths.gain * scatterers.aspect_factor(block.rotation, block.positions[:, idx, :], vin, vout, idx)
    below = block.positions[:, :, 2][:, idx] < 0.0
    if below.any():
        paths.gain = np.where(below, 0.0, paths.gain)
    paths.doppler = np.where(paths.gain != 0, paths.doppler, np.nan)
    return paths


def streak_frames(spectrogram, noise, rise_db=6.0):
    """Frames of a full-band streak [T] bool, and each frame's rise [dB]: the median over all Doppler bins of the
    frame's power (its floor) above the floor of the same frame of ``noise`` (the run's own receiver noise alone:
    the same seed with no point above the water) by more than ``rise_db``. A switch of a point's amplitude inside
    a frame spreads over every Doppler bin and lifts the whole column; the micro-Doppler ridge occupies a minority
    of the bins and does not move the median."""
    floor = np.median(10 * np.log10(np.asarray(spectrogram.power, float)), axis=0)
    ref = np.median(10 * np.log10(np.asarray(noise.power, float)), axis=0)
    return floor - ref > rise_db, floor - ref


# -- the taper ----------------------------------------------------------------------------------------------------
def test_waterline_factor_is_the_gaussian_probability_of_being_dry():
    s = 0.12
    h = np.array([-9 * s, -s, 0.0, s, 2 * s, 10.0])
    ref = [0.0] + [0.5 * math.erfc(-x / (s * math.sqrt(2))) for x in h[1:]]  # Phi(h / sigma), from math
    np.testing.assert_allclose(base.waterline_factor(h, s), ref, rtol=1e-14, atol=0)
    assert abs(base.waterline_factor(np.array([s]), s)[0] - 0.8413447460685429) < 1e-12
    # a still sea: the hard rule, exactly 1.0 above (bit-for-bit products) and 0 below
    np.testing.assert_array_equal(base.waterline_factor(np.array([-1e-9, 0.0, 3.0]), 0.0), [0.0, 1.0, 1.0])


def test_wave_elevation_is_the_sea_that_moves_the_ship(points):
    """WaveField.elevation at the mean-track reference point (earth frame, wave frequencies) equals the elevation the
    motion synthesis gives there (ship frame, encounter frequencies): one wave field, two independent evaluations."""
    from shipsim.clutter.spectrum import WaveField

    plan = build.plan(_cfg(points))
    model = build.build_motion(plan, build.streams(plan.seed)["motion"])
    t = plan.t[::50]
    series = model.synthesize(t, with_elevation=True)
    ref = plan.track.mean_position(t)
    wf = WaveField(model.omega, model.chi, model.wave_coef, plan.track.course, plan.track.p0)
    z = wf.elevation(t, ref[:, :1], ref[:, 1:2])[:, 0]
    assert np.std(series.elevation) > 0.3  # sea state 4: Hs 1.88 m, rms 0.47 m
    np.testing.assert_allclose(z, series.elevation, atol=1e-9 * np.abs(series.elevation).max())
    assert abs(wf.rms_elevation - 1.88 / 4) < 0.05  # sqrt(sum |c|^2 / 2) = Hs / 4


# -- the spectrogram ----------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def ss4_runs(points):
    cfg = _cfg(points)
    with pytest.warns(UserWarning, match="below the waterline"):  # the point is meant to be under water
        noise = run(_cfg(points.parent / "under_water.csv"))
    new = run(cfg)
    mp = pytest.MonkeyPatch()
    mp.setattr(simulate_mod, "WATERLINE_SPREAD", 0.0)  # no wave field reaches the rules: ...
    mp.setattr(base, "_point_rules", _today_point_rules)  # ... and today's hard rule at z = 0
    try:
        old = run(cfg)
    finally:
        mp.undo()
    return new, old, noise


def test_no_full_band_streaks_in_the_sea_state_4_spectrogram(ss4_runs):
    new, old, noise = ss4_runs
    s_old, rise_old = streak_frames(old.cases[0].spectrogram, noise.cases[0].spectrogram)
    s_new, rise_new = streak_frames(new.cases[0].spectrogram, noise.cases[0].spectrogram)
    # the criterion fails on the hard rule at z = 0: 503 of 610 frames, columns lifted 11 dB (median) to 18 dB
    assert s_old.sum() >= 200 and rise_old.max() > 12.0, (s_old.sum(), rise_old.max())
    # following the sea with the taper: no streak, every frame's floor within 3 dB of the noise (found: 1.0 dB)
    assert s_new.sum() == 0 and rise_new.max() < 3.0, (s_new.sum(), rise_new.max())
    # the ship itself is unchanged: the same micro-Doppler ridge power (within 1 dB)
    p_new, p_old = new.cases[0].spectrogram.power, old.cases[0].spectrogram.power
    assert abs(10 * np.log10(p_new.max() / p_old.max())) < 1.0


def test_no_point_switches_on_or_off_between_pulses(points):
    """The points' wetness follows the local surface continuously: the largest pulse-to-pulse change of any
    point's waterline factor is small, where the calm-plane rule switches points fully on and off."""
    from shipsim.clutter.spectrum import WaveField
    from shipsim.ship.kinematics import scatterer_states

    plan = build.plan(_cfg(points))
    model = build.build_motion(plan, build.streams(plan.seed)["motion"]).with_dofs(plan.cases[0].dofs)
    series = model.synthesize(plan.t)
    pos, *_ = scatterer_states(plan.track, series, plan.scatterers.positions)
    wf = WaveField(model.omega, model.chi, model.wave_coef, plan.track.course, plan.track.p0)
    zeta = wf.elevation(plan.t, pos[..., 0], pos[..., 1])
    hard = (pos[..., 2] >= 0).astype(int)
    switches = int(np.abs(np.diff(hard, axis=0)).sum())
    assert switches >= 20  # the calm-plane rule: dozens of full on/off switches in 10 s
    f = base.waterline_factor(pos[..., 2] - zeta, base.WATERLINE_SPREAD * wf.rms_elevation)
    assert np.abs(np.diff(f, axis=0)).max() < 0.05
    assert f.min() == 0.0 and f.max() == 1.0  # points do go under and come out


# -- the still sea --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("own_points", [True, False])
def test_a_still_sea_gives_todays_result_bit_for_bit(monkeypatch, points, own_points):
    cfg = _cfg(points, hs_m=0.0) if own_points else config.validate(
        {**yaml.safe_load(open(SS4)), "sea": {"hs_m": 0.0, "heading_deg": 45}})  # the ship's own points too
    plan = build.plan(cfg)
    model = build.build_motion(plan, build.streams(plan.seed)["motion"])
    assert not np.any(model.wave_coef)  # Hs = 0: no wave, no wave field reaches the backends
    new = run(cfg)
    monkeypatch.setattr(base, "_point_rules", _today_point_rules)
    old = run(cfg)
    for a, b in zip(new.cases, old.cases):
        assert a.echo.tobytes() == b.echo.tobytes()
        assert np.array_equal(a.doppler, b.doppler, equal_nan=True)


# -- PO facets clipped at the surface ---------------------------------------------------------------------------
def _fine_reference(q, v, h, levels=6):
    """\\int exp(j q.(r - c)) dS over the part of triangle v [3, 3] where the linear height h [3] > 0, c the
    triangle's centroid: midpoint subdivision into 4^levels triangles, each kept when its centroid is above, each
    integrated exactly (shipsim.em.po.triangle_integral, referenced to c)."""
    from shipsim.em.po import triangle_integral

    c = v.mean(axis=0)
    tris = [(v, h)]
    for _ in range(levels):
        nxt = []
        for tv, th in tris:
            m = 0.5 * (tv[[0, 1, 2]] + tv[[1, 2, 0]])
            mh = 0.5 * (th[[0, 1, 2]] + th[[1, 2, 0]])
            for a, b, cc in ((0, 0, 2), (1, 1, 0), (2, 2, 1)):
                nxt.append((np.array([tv[a], m[b], m[cc]]), np.array([th[a], mh[b], mh[cc]])))
            nxt.append((m, mh))
        tris = nxt
    keep = [tv for tv, th in tris if th.mean() > 0]
    if not keep:
        return 0j
    tv = np.array(keep)
    vals = triangle_integral(q[None, :], tv)  # referenced to each small centroid: shift to c
    cen = tv.mean(axis=1)
    return complex(np.sum(vals * np.exp(1j * (cen - c) @ q)))


@pytest.mark.parametrize("h", [(0.7, -0.4, -0.9), (0.5, 0.2, -0.6), (1.0, 2.0, 0.5), (-0.1, -0.2, -0.3),
                               (0.0, 0.0, -1.0), (0.3, -0.3, 0.0)])
def test_clipped_facet_integral_against_a_fine_subdivision(h):
    from shipsim.backends.po import clipped_tri_integral
    from shipsim.em.po import tri_integral

    v = np.array([[0.0, 0.0, 0.0], [1.2, 0.1, 0.0], [0.3, 0.9, 0.2]])
    h = np.array(h)
    c = v.mean(axis=0)
    area = 0.5 * np.linalg.norm(np.cross(v[1] - v[0], v[2] - v[0]))
    for q in (np.zeros(3), np.array([3.0, -2.0, 1.0]), np.array([20.0, 11.0, -5.0])):
        ph = (v - c) @ q
        got = clipped_tri_integral(ph[0], ph[1], ph[2], h[0], h[1], h[2], area)
        ref = _fine_reference(q, v, h)
        # the subdivision's staircase error (halves with each level): 1e-4 of the area, 8e-3 where the cut runs
        # through a vertex along the subdivision's own edges; a wrong piece would be off by > 5 % of the area
        tol = 1e-2 if np.any(h == 0) else 1.5e-3
        assert abs(got - ref) <= tol * area, (h, q, got, ref)
        if np.all(h > 0):
            assert got == tri_integral(ph[0], ph[1], ph[2], area)  # fully dry: today's facet, exactly
    # q = 0: the emerged area, analytic (one vertex above: t_b t_c of the triangle)
    if np.sum(h > 0) == 1 and h[0] > 0:
        tb, tc = h[0] / (h[0] - h[1]), h[0] / (h[0] - h[2])
        assert abs(clipped_tri_integral(0.0, 0.0, 0.0, *h, area) - area * tb * tc) < 1e-15


def test_clipped_facet_emerges_continuously():
    """A facet rising through the surface: its integral changes continuously with the water level (no switch)."""
    from shipsim.backends.po import clipped_tri_integral

    v = np.array([[0.0, 0.0, -0.5], [1.0, 0.0, 0.3], [0.2, 0.0, 0.6]])
    c = v.mean(axis=0)
    area = 0.5 * np.linalg.norm(np.cross(v[1] - v[0], v[2] - v[0]))
    q = np.array([0.0, 0.0, 40.0])
    ph = (v - c) @ q
    levels = np.linspace(-0.7, 0.8, 3001)
    vals = np.array([clipped_tri_integral(*ph, *(v[:, 2] - z), area) for z in levels])
    assert abs(vals[0] - clipped_tri_integral(*ph, 1.0, 1.0, 1.0, area)) < 1e-15 and vals[-1] == 0
    assert np.abs(np.diff(vals)).max() < 2e-3 * area


class _FlatSea:
    """A sea surface at a constant level [m] (the PoseBlock's ``sea_surface`` interface)."""

    def __init__(self, level):
        self.level = level

    def elevation(self, x, y):
        return np.full(np.shape(x), float(self.level))


def test_po_plate_through_the_waterline_scatters_with_its_emerged_area(tmp_path):
    """A 1 m x 1 m plate from z = -0.5 to +0.5 m, broadside, under a sea at level c: the PO backend's RCS is
    4 pi A^2 / lambda^2 with A = (0.5 - c) m^2 the emerged area (within 0.1 dB), and it follows c continuously,
    where the centroid test of a still sea can only count whole facets."""
    from test_po import _block, _context, _mitsuba_ok, _rcs_of, box

    if not _mitsuba_ok():
        pytest.skip("Mitsuba (the rt extra) not installed")

    from shipsim.backends.po import PoBackend

    R0 = 5000.0
    mesh = box((-0.005, -0.5, -0.5), (0.005, 0.5, 0.5))
    ctx, radar = _context(tmp_path, mesh, height=1.0, max_facet_m=0.3)
    be = PoBackend(ctx)
    rng = math.dist((R0, 0, 0.0), radar.position)
    unit = 4 * math.pi / radar.wavelength**2
    sig = {}
    for c in (-0.25, 0.0, 0.1, 0.101, 0.25):
        b = _block([R0, 0, 0])
        b = base.PoseBlock(b.t, b.positions, b.velocities, b.reference, b.reference_velocity, b.rotation,
                           b.angular_velocity, wave_elevation=np.full(b.positions.shape[:2], c), waterline_sigma=0.1,
                           sea_surface=_FlatSea(c))
        sig[c] = _rcs_of(be.paths(b), radar, rng, rng)
        area = 0.5 - c
        assert abs(10 * np.log10(sig[c] / (unit * area**2))) < 0.1, (c, sig[c] / unit)
    assert 0 < sig[0.1] / sig[0.101] - 1 < 0.01  # 1 mm of water: 0.5 % of the RCS, not a facet's step


def test_wave_elevation_is_bit_identical_whatever_the_thread_count(tmp_path):
    import os
    import subprocess
    import sys

    code = ("import numpy as np, hashlib\n"
            "from shipsim.clutter.spectrum import WaveField\n"
            "r = np.random.default_rng(3)\n"
            "w = WaveField(r.uniform(0.3, 3, 200), r.uniform(-1, 1, 200), r.normal(size=200) + 1j * r.normal(size=200),"
            " 0.7, (5000.0, 10.0, 0.0))\n"
            "t = np.arange(997) / 500.0\n"
            "z = w.elevation(t, 5000 + r.normal(size=(997, 37)) * 20, r.normal(size=(997, 37)) * 5)\n"
            "print(hashlib.sha256(z.tobytes()).hexdigest())\n")
    out = []
    for n in ("1", "2"):
        env = {**os.environ, "NUMBA_NUM_THREADS": n}
        r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=tmp_path)
        assert r.returncode == 0, r.stderr
        out.append(r.stdout.strip())
    assert out[0] == out[1] and len(out[0]) == 64


def test_vectorized_sine_and_cosine_against_libm():
    """The kernels' own cosine and sine (a reduced Taylor polynomial that LLVM vectorizes, shipsim/_trig.py) against
    numpy's libm, an independent implementation: within 2.2e-16 over small phases, the multiples of pi/2 and their
    neighbours (where the quadrant changes), and phases up to PHASE_MAX; exact at 0; NaN kept."""
    from shipsim import _trig as T

    r = np.random.default_rng(11)
    q = np.arange(-40000, 40001, 7.0)
    x = np.concatenate([r.uniform(-4, 4, 200000), r.uniform(-1e4, 1e4, 200000),
                        r.uniform(-1, 1, 20000) * T.PHASE_MAX, q * (math.pi / 2),
                        np.nextafter(q * (math.pi / 2), np.inf), (q + 0.5) * (math.pi / 2),
                        [T.PHASE_MAX, -T.PHASE_MAX, 1e-300, 0.0]])
    c, s = T.sincos_array(x, np.empty_like(x), np.empty_like(x))
    assert np.max(np.abs(c - np.cos(x))) <= 2.2e-16 and np.max(np.abs(s - np.sin(x))) <= 2.2e-16
    c0, s0 = T.sincos_array(np.array([0.0, np.nan]), np.empty(2), np.empty(2))
    assert c0[0] == 1.0 and s0[0] == 0.0 and np.isnan(c0[1]) and np.isnan(s0[1])
    assert T._P1 + T._P2 == math.pi / 2 and T._P1 * 2**29 == int(T._P1 * 2**29)  # the two parts of pi/2


def test_phasor_table_against_numpy():
    """The motion synthesis's phasor table (vectorized sine and cosine) against numpy's exp(j omega k dt)."""
    from shipsim import _trig as T

    w = np.random.default_rng(2).uniform(0.2, 17.0, 50)
    tr, ti = T.phasor_table(w, 0.002, 3001, np.empty((50, 3001)), np.empty((50, 3001)))
    ref = np.exp(1j * np.outer(w, np.arange(3001) * 0.002))
    assert np.max(np.abs(tr - ref.real)) <= 2.2e-16 and np.max(np.abs(ti - ref.imag)) <= 2.2e-16


def _elevation_twin(wf, t, x, y):
    """The naive numpy sum of the elevation, component by component with numpy's cosine (the kernel's twin)."""
    out = np.zeros(x.shape)
    kx, ky = wf.k * wf.kx, wf.k * wf.ky
    for n in range(wf.omega.size):
        ph = wf.omega[n] * t[:, None] - kx[n] * (x - wf.p0[0]) - ky[n] * (y - wf.p0[1]) + np.angle(wf.c[n])
        out += np.abs(wf.c[n]) * np.cos(ph)
    return out


@pytest.mark.parametrize("far", [False, True])
def test_elevation_kernel_against_its_numpy_twin(far):
    """WaveField.elevation against the naive numpy sum: the vectorized kernel, and libm's for phases beyond
    PHASE_MAX (a point 3e5 km away), to rounding of the sum (1e-14 of sum |c_n|); rows of odd length (the
    vector loop's scalar tail)."""
    from shipsim import _trig as E
    from shipsim.clutter.spectrum import WaveField

    r = np.random.default_rng(5)
    om = r.uniform(0.3, 17.0, 200)
    wf = WaveField(om, r.uniform(-1, 1, 200), (r.normal(size=200) + 1j * r.normal(size=200)) * 0.05, 0.7,
                   (5000.0, 10.0, 0.0))
    t = 3.0 + np.arange(61) / 500.0
    off = 3e8 if far else 0.0
    x = 5000 + off + r.normal(size=(61, 37)) * 20
    y = r.normal(size=(61, 37)) * 5
    assert (np.max(wf.k) * np.max(np.abs(x - 5000)) > E.PHASE_MAX) == far  # the branch it tests
    got = wf.elevation(t, x, y)
    np.testing.assert_allclose(got, _elevation_twin(wf, t, x, y), rtol=0, atol=1e-14 * np.abs(wf.c).sum())


# -- the elevation only where it is needed (WaveField.elevation_near) --------------------------------------------
def _near_case(sea_state):
    from shipsim import config
    from shipsim.clutter.spectrum import WaveField
    from shipsim.pipeline import build
    from shipsim.ship.kinematics import scatterer_states

    cfg = config.validate({"sea": {"sea_state": sea_state}, "duration_s": 2.0, "ship": {"hull": "box"}})
    plan = build.plan(cfg)
    model = build.build_motion(plan)
    series = model.synthesize(plan.t)
    pos, vel, *_ = scatterer_states(plan.track, series, plan.scatterers.positions, slice(0, 1000), angular=True)
    waves = WaveField(model.omega, model.chi, model.wave_coef, plan.track.course, plan.track.p0)
    return waves, plan.t[:1000], pos, vel


def test_block_motion_kernels_against_their_numpy_twins():
    """The velocity spread and the acceleration bounds of elevation_near (compiled loops) against their numpy twins:
    the same values to rounding of the mean (1e-12), on a ship's block and on hand-made velocities whose bounds are
    known (a point turning on a circle: acceleration r w^2, jerk r w^3)."""
    from shipsim.clutter import _elevation as E
    from shipsim.clutter import spectrum as S

    _, t, pos, vel = _near_case(4)
    vel = np.ascontiguousarray(vel)
    got, want = E.velocity_spread(vel), S.velocity_spread_numpy(vel)
    for g, w in zip(got, want):
        np.testing.assert_allclose(g, w, rtol=1e-12, atol=1e-15)
    sel = np.array([0, 3, vel.shape[1] - 1])
    dt = float(t[1] - t[0])
    np.testing.assert_allclose(E.acceleration_bounds(vel, sel, dt), S.acceleration_bounds_numpy(vel, sel, dt),
                               rtol=1e-12)
    rad, om = 2.0, 1.5
    dt = 3 * 2 * math.pi / om / 4000  # three whole turns: the mean velocity is zero
    tt = np.arange(4000) * dt
    circ = np.zeros((tt.size, 2, 3))
    circ[:, 1, 0], circ[:, 1, 1], circ[:, 1, 2] = -rad * om * np.sin(om * tt), rad * om * np.cos(om * tt), 0.7
    vbx, vby, dv, vz = E.velocity_spread(circ)
    assert abs(vbx) < 1e-12 and abs(vby) < 1e-12 and vz.tolist() == [0.0, 0.7]
    assert dv[0] == pytest.approx(math.hypot(vbx, vby)) and dv[1] == pytest.approx(rad * om, rel=1e-3)
    acc, jerk = E.acceleration_bounds(circ, np.array([1]), dt)
    assert acc == pytest.approx(rad * om**2, rel=1e-3) and jerk == pytest.approx(rad * om**3, rel=1e-3)
    assert E.acceleration_bounds(circ, np.array([0]), dt) == (0.0, 0.0)
    bad = circ.copy()
    bad[7, 1, 2] = np.nan  # a NaN propagates as in the twins (numpy's max)
    assert np.isnan(E.velocity_spread(bad)[3][1]) and np.isnan(S.velocity_spread_numpy(bad)[3][1])
    bad[9, 1, 0] = np.nan
    assert all(np.isnan(E.acceleration_bounds(bad, np.array([1]), dt)))
    assert all(np.isnan(S.acceleration_bounds_numpy(bad, np.array([1]), dt)))


@pytest.mark.parametrize("sea_state", [4, 6])
def test_elevation_near_is_the_exact_elevation_where_it_matters(sea_state, monkeypatch):
    """Points skipped (-inf) have a waterline factor of exactly 1 on every pulse with the exact elevation; the
    others get the exact elevation within INTERP_TOL sigma_w (a local Lagrange interpolant between exact knots), exactly with
    interp=1; the knots are spaced more than one pulse apart (work is removed)."""
    from shipsim.clutter.spectrum import INTERP_TOL
    from shipsim.backends.base import waterline_factor

    from shipsim.clutter import spectrum as S

    waves, t, pos, vel = _near_case(sea_state)
    sigma = 0.25 * waves.rms_elevation
    exact = waves.elevation(t, pos[..., 0], pos[..., 1])
    groups = []
    split = S.component_groups
    monkeypatch.setattr(S, "component_groups", lambda *a, **k: groups.append(split(*a, **k)) or groups[-1])
    near = waves.elevation_near(t, pos, vel, sigma)
    assert len(groups[0]) == 2  # the slow and the fast components apart: the branch is tested
    skipped = np.isneginf(near[0])
    assert np.all(np.isneginf(near[:, skipped])) and np.all(np.isfinite(near[:, ~skipped]))
    assert np.all(waterline_factor(pos[:, skipped, 2] - exact[:, skipped], sigma) == 1.0)
    assert np.all(waterline_factor(pos[:, skipped, 2] - near[:, skipped], sigma) == 1.0)
    err = np.max(np.abs(near[:, ~skipped] - exact[:, ~skipped]))
    assert err <= INTERP_TOL * sigma
    assert 0 < np.count_nonzero(near[:, ~skipped][:, 0] != exact[:, ~skipped][:, 0])  # interpolated
    every = waves.elevation_near(t, pos, vel, sigma, interp=1)
    np.testing.assert_array_equal(every[:, ~skipped], exact[:, ~skipped])
    assert 0 < skipped.sum() < skipped.size  # both kinds occur: the test tests both branches


def test_knot_stencils_bound_and_exactness():
    """The interpolant's stencils (knot_stencils): knots at the block's first and last pulse, the weights of each
    pulse sum to 1 and reproduce any polynomial of degree 5 exactly (Lagrange through 6 nodes: an analytic
    identity), a knot keeps its value (weight 1), and the node-polynomial bound holds at every pulse, the
    one-sided ends included (they got extra knots)."""
    from shipsim.clutter.spectrum import knot_stencils

    npul, h, tol = 1000, 30, 1e-6
    scale = 0.9 * tol / ((2.5 * 1.5 * 0.5) ** 2 * h**6)  # the interior's centred stencils just within tol
    knots, start, w = knot_stencils(npul, h, scale, tol)
    assert knots[0] == 0 and knots[-1] == npul - 1 and np.all(np.diff(knots) > 0)
    p = np.arange(npul, dtype=float)
    nodes = knots[start[:, None] + np.arange(6)].astype(float)
    assert np.all(np.abs(np.prod(p[:, None] - nodes, axis=1)) * scale <= tol)
    assert np.diff(knots)[:2].max() < h and np.diff(knots)[5:-5].min() == h  # refined at the ends only
    np.testing.assert_allclose(w.sum(axis=1), 1.0, rtol=0, atol=1e-12)
    u = p / npul
    f = lambda x: 0.3 - 2 * x + 5 * x**2 - x**3 + 4 * x**4 - 3 * x**5  # noqa: E731
    fk = f(knots / npul)
    interp = np.sum(w * fk[start[:, None] + np.arange(6)], axis=1)
    np.testing.assert_allclose(interp, f(u), rtol=0, atol=1e-11)
    assert np.array_equal(interp[knots], fk)  # exact at the knots
    assert knot_stencils(5, 1, scale, tol) is None and knot_stencils(100, 1, scale, tol) is None


def test_component_groups_partition_the_components_and_the_tolerance():
    """The components' split for interpolation: every component once, ascending indices, the tolerances summing
    to the total; the slow group (small sixth-derivative bounds) on wider knots; and fewer knot evaluations than
    one group at the common spacing (the point of the split). A flat set of bounds stays one group."""
    from shipsim.clutter.spectrum import component_groups, knot_spacing

    w = np.linspace(0.5, 17.0, 200)
    b6 = np.where(w < 2, 0.05, 0.001) * (4 * w) ** 6  # long waves, and a tail of small amplitudes at large rates
    g = component_groups(b6, 1e-4, 0.002)
    assert len(g) == 2
    idx = np.concatenate([c for c, _, _ in g])
    assert sorted(idx.tolist()) == list(range(200)) and all(np.all(np.diff(c) > 0) for c, _, _ in g)
    assert sum(t for _, _, t in g) == pytest.approx(1e-4)
    (slow, hs, ts), (fast, hf, tf) = g
    assert hs > hf and b6[slow].max() <= b6[fast].min()
    assert hs == knot_spacing(b6[slow].sum(), ts, 0.002) and hf == knot_spacing(b6[fast].sum(), tf, 0.002)
    h1 = int(knot_spacing(b6.sum(), 1e-4, 0.002))
    assert slow.size / hs + fast.size / hf < 200 / h1
    assert len(component_groups(np.ones(10), 1e-4, 0.002)) == 1


@pytest.mark.parametrize("phase", [0.0, 0.7, 1.9, 2.8])
def test_elevation_near_ends_hold_the_bound_at_the_spacing_limit(phase):
    """One wave at a still point, the budget set so that the knot spacing is at its limit in the block's interior
    (LAGRANGE_C (h dt)^6 a omega^6 just within it): the one-sided stencils at the block's ends would exceed the
    budget by up to 4x, and elevation_near keeps every pulse within it (the ends refined with the bound's own
    scale: a wrong power of dt in it fails here)."""
    from shipsim.clutter.spectrum import INTERP_TOL, LAGRANGE_C, WaveField

    om, a, dt, h = 2.5, 0.4, 0.002, 40
    wf = WaveField(np.array([om]), np.array([0.0]), np.array([a * np.exp(1j * phase)]), 0.0, np.zeros(3))
    t = np.arange(1000) * dt
    pos, vel = np.zeros((t.size, 1, 3)), np.zeros((t.size, 1, 3))
    sigma = LAGRANGE_C * (h * dt) ** 6 * a * om**6 / INTERP_TOL * 1.000001  # spacing h exactly
    exact = wf.elevation(t, pos[..., 0], pos[..., 1])
    near = wf.elevation_near(t, pos, vel, sigma, margin=1e9)
    err = np.abs(near - exact)[:, 0]
    assert err.max() <= INTERP_TOL * sigma
    assert err[h * 3:-h * 3].max() > 0.2 * INTERP_TOL * sigma  # the interior is near its budget: a sharp case


@pytest.mark.parametrize("amplitude,omega_m", [(5.0, 0.6), (2.0, 2.0), (0.5, 6.0), (0.3, 8.0)])
def test_elevation_near_bound_holds_for_an_accelerating_point(amplitude, omega_m):
    """A point swinging across a short wave (accelerations 1.8 to 19 m/s^2, up to 10x a ship's): the chosen knot
    spacing keeps the interpolated elevation within INTERP_TOL sigma of the exact sum on every pulse, the block's
    ends included (the knots never leave the point's real path), and interpolates (knots more than a pulse
    apart)."""
    import math

    from shipsim.clutter import spectrum as S
    from shipsim.clutter.spectrum import INTERP_TOL, WaveField

    om = np.array([2.5])
    wf = WaveField(om, np.array([math.pi]), np.array([0.05 + 0j]), 0.0, np.zeros(3))
    dt, npul = 0.002, 1000
    t = 100.0 + np.arange(npul) * dt  # not at zero: the times' own rounding must not break the even spacing
    x = amplitude * np.sin(omega_m * t)
    pos, vel = np.zeros((npul, 1, 3)), np.zeros((npul, 1, 3))
    pos[:, 0, 0], vel[:, 0, 0] = x, amplitude * omega_m * np.cos(omega_m * t)
    sigma = 1e-3
    exact = wf.elevation(t, pos[..., 0], pos[..., 1])
    near = wf.elevation_near(t, pos, vel, sigma, margin=1e9)
    assert np.max(np.abs(near - exact)) <= INTERP_TOL * sigma
    assert 0 < np.count_nonzero(near[:, 0] != exact[:, 0])  # interpolated somewhere
    k = om[0] ** 2 / 9.80665
    # the bound against its definition: a pure rate gives r^6; the curvature and its turning add to it
    assert S.sixth_derivative_bound(3.0, 0.0) == 3.0**6
    assert S.sixth_derivative_bound(1.0, 1.0, 1.0) == 203  # B_6(1, ..., 1): the Bell number of 6
    assert S.sixth_derivative_bound(3.0, k * amplitude * omega_m**2, omega_m) > 3.0**6


def test_waterline_factor_is_exactly_one_nine_sigma_up():
    from shipsim.backends.base import waterline_factor

    assert waterline_factor(np.array([9.0, 9.5, 50.0, np.inf]), 1.0).tolist() == [1.0, 1.0, 1.0, 1.0]


def test_waterline_factor_kernel_against_scipy_erfc():
    """The waterline factor's compiled loop (math.erfc) against scipy.special.erfc, an independent implementation:
    within a few ulps over +-10 sigma, exactly 0 below -8 sigma and exactly 1 from 9 sigma up, NaN kept, and the
    shape of the input kept."""
    from scipy.special import erfc

    from shipsim.backends.base import waterline_factor

    sigma = 0.117
    h = np.linspace(-10, 10, 20200).reshape(101, 200)[:, :-1] * sigma  # a non-contiguous view too
    got = waterline_factor(h, sigma)
    want = np.where(h < -8 * sigma, 0.0, 0.5 * erfc(-h / (sigma * np.sqrt(2.0))))
    assert got.shape == h.shape
    np.testing.assert_allclose(got, want, rtol=1e-14, atol=1e-300)
    assert np.all(got[h < -8 * sigma] == 0.0) and np.all(got[h >= 9 * sigma] == 1.0)
    assert np.isnan(waterline_factor(np.array([np.nan]), sigma)[0])
    assert waterline_factor(np.array([np.inf, -np.inf]), sigma).tolist() == [1.0, 0.0]
