"""RAOs by BEM (shipsim.motion.bem, Capytaine) against independent references.

References: exact box hydrostatics; Capytaine's own hydrostatics; the quasi-static limits of ClosedFormRAO (whose
signs are tested in test_motion.py); undamped natural frequencies from hydrostatics + BEM added mass; mirror
symmetry; and the ShipX (VERES 4.02.3) strip-theory RAOs of the S-175 container ship from Fossen's MSS toolbox
(shared/data/s175/, see its PROVENANCE.md). Coarse meshes keep the default run fast; the fine S-175 comparison
is marked slow (run it with ``-m slow`` or SHIPSIM_RUN_SLOW=1).
"""

import math
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

try:
    import capytaine  # noqa: F401
except ImportError:  # pragma: no cover - depends on the environment
    pytest.skip("capytaine is not installed (pip install 'shipsim[bem]'); BEM RAO tests skipped",
                allow_module_level=True)

from shipsim.constants import G, RHO_SEAWATER
from shipsim.motion import bem
from shipsim.motion.bem import solve as bem_solve  # the grid defaults and compute_raos are looked up there
from shipsim.motion.rao import LCU_1610, ClosedFormRAO, ShipParticulars, TableRAO, load_rao_table
from shipsim.ship.hull import box, landing_craft_hull

REPO = Path(__file__).resolve().parents[1]
S175 = REPO.parent / "shared" / "data" / "s175"
RG = RHO_SEAWATER * G


# ------------------------------------------------------------------------------------------ hydrostatics
def _box_mesh(L=20.0, B=6.0, T=2.0, x0=0.0, top=1.5):
    return box((x0 - L / 2, -B / 2, -T), (x0 + L / 2, B / 2, top))


@pytest.mark.parametrize("x0", [0.0, 3.0])
def test_box_hydrostatics_exact(x0):
    L, B, T, GM = 20.0, 6.0, 2.0, 1.2
    v, f = bem.wetted_hull(*_box_mesh(L, B, T, x0), max_panel_size=1.5)
    assert v[:, 2].max() <= 1e-12 and v[:, 2].min() == pytest.approx(-T)
    h = bem.hydrostatics(v, f, gm=GM)
    V = L * B * T
    assert h.volume == pytest.approx(V, rel=1e-12)
    np.testing.assert_allclose(h.centre_of_buoyancy, [x0, 0, -T / 2], atol=1e-9)
    assert h.waterplane_area == pytest.approx(L * B, rel=1e-12)
    assert h.bm_t == pytest.approx(B * B / (12 * T), rel=1e-12)
    assert h.bm_l == pytest.approx((L * L / 12 + x0 * x0) / T, rel=1e-12)  # about the origin
    C = h.stiffness
    assert C[2, 2] == pytest.approx(RG * L * B, rel=1e-12)
    assert C[3, 3] == pytest.approx(RG * V * GM, rel=1e-12)  # GM_T with BM = B^2/(12 T)
    zg = -T / 2 + B * B / (12 * T) - GM
    gm_l = L * L / (12 * T) - T / 2 - zg  # about the centre of flotation: BM_L = L^2/(12 T)
    assert C[4, 4] == pytest.approx(RG * V * gm_l + RG * L * B * x0 * x0, rel=1e-12)
    assert C[2, 4] == pytest.approx(-RG * L * B * x0, abs=1e-6 * C[2, 2])
    assert h.kg == pytest.approx(zg + T)
    assert h.mass == pytest.approx(RHO_SEAWATER * V)
    # mass matrix about the origin: M15 = m zg, M35 = -m xg, I55 = m (kyy^2 + xg^2 + zg^2)
    m = h.mass
    assert h.mass_matrix[0, 4] == pytest.approx(m * zg) and h.mass_matrix[2, 4] == pytest.approx(-m * x0)
    kyy = h.radii_of_gyration[1]
    assert h.mass_matrix[4, 4] == pytest.approx(m * (kyy**2 + x0**2 + zg**2))


def test_hydrostatics_match_capytaine():
    cpt = pytest.importorskip("capytaine")
    v, f = bem.wetted_hull(*_box_mesh(x0=2.0), max_panel_size=0.6)
    mine = bem.hydrostatics(v, f, gm=1.0)
    body = cpt.FloatingBody(mesh=cpt.Mesh(v, f), dofs=cpt.rigid_body_dofs(rotation_center=np.zeros(3)),
                            mass=mine.mass, center_of_mass=mine.centre_of_gravity)
    assert body.volume == pytest.approx(mine.volume, rel=1e-9)
    np.testing.assert_allclose(body.center_of_buoyancy, mine.centre_of_buoyancy, atol=1e-9)
    assert body.waterplane_area == pytest.approx(mine.waterplane_area, rel=1e-9)
    K = body.compute_hydrostatic_stiffness(rho=RHO_SEAWATER, g=G).values
    # C33, C35 integrate linear functions (Capytaine's one-point panel quadrature is exact); C44, C55 need the
    # second moments of the waterplane, where that quadrature errs by O(panel^2) (0.4 % on 0.6 m panels here)
    for (i, j), rel in (((2, 2), 1e-9), ((2, 4), 1e-9), ((3, 3), 1e-2), ((4, 4), 1e-2)):
        assert K[i, j] == pytest.approx(mine.stiffness[i, j], rel=rel, abs=1e-9 * mine.stiffness[2, 2]), (i, j)


def test_clip_and_refine_lcu_hull():
    v, f = bem.wetted_hull(*landing_craft_hull(), max_panel_size=2.0)
    assert v[:, 2].max() <= 1e-12
    e = np.linalg.norm(v[f][:, [1, 2, 0]] - v[f], axis=2)
    assert e.max() <= 1.5 * 2.0 and 0.8 * 2.0 <= e.mean() <= 2.0
    assert bem.is_port_starboard_symmetric(v, f)
    h = bem.hydrostatics(v, f)
    assert h.volume == pytest.approx(39.1 * 8.8 * 1.9, rel=1e-12)  # the box hull below the waterline
    # the refinement rule follows the shortest wavelength
    assert bem.panel_size_rule(3.0) == pytest.approx(2 * math.pi * G / 9.0 / 6.0)


def test_shipsim_import_stays_light():
    code = "import sys, shipsim, shipsim.motion.bem; assert 'capytaine' not in sys.modules, 'capytaine imported'"
    env = dict(os.environ, PYTHONPATH=str(REPO))
    subprocess.run([sys.executable, "-c", code], check=True, env=env, cwd=REPO)


# ------------------------------------------------------------------------------------------ CSV and speed
def test_csv_round_trip_with_speeds(tmp_path):
    rng = np.random.default_rng(1)
    om = np.array([0.3, 0.7, 1.1])
    hd = np.radians([0.0, 90.0, 180.0, 270.0])
    speeds = [0.0, 2.0, 5.0]
    tabs = [{d: 0.5 * (rng.normal(size=(4, 3)) + 1j * rng.normal(size=(4, 3))) for d in ("heave", "roll")}
            for _ in speeds]
    p = bem.write_rao_table(tmp_path / "t.csv", om, hd, tabs, speeds=speeds, header={"source": "test"})
    t = load_rao_table(p)
    np.testing.assert_allclose(t.speed, speeds)
    for k, tab in enumerate(tabs):
        for d in tab:
            np.testing.assert_allclose(t.values[d][k], tab[d], rtol=1e-8, atol=1e-9)
        got = t(om[None, :], hd[:, None], speeds[k])
        np.testing.assert_allclose(got["heave"], tab["heave"], rtol=1e-8, atol=1e-9)
    mid = t(om[None, :], hd[:, None], 3.5)["roll"]  # linear in speed between 2 and 5 m/s
    np.testing.assert_allclose(mid, 0.5 * (tabs[1]["roll"] + tabs[2]["roll"]), rtol=1e-8, atol=1e-9)
    np.testing.assert_allclose(t(om, 0.0, 9.0)["roll"], t(om, 0.0, 5.0)["roll"])  # held beyond the last speed
    # a one-speed table keeps the old format (no speed column) and ignores the speed argument
    p1 = bem.write_rao_table(tmp_path / "one.csv", om, hd, tabs[0])
    assert "speed_m_s" not in p1.read_text()
    t1 = load_rao_table(p1)
    assert t1.speed is None
    np.testing.assert_allclose(t1(om, np.pi / 2, 4.0)["roll"], tabs[0]["roll"][1], rtol=1e-8, atol=1e-9)


# ------------------------------------------------------------------------------------------ LCU by BEM
OMEGA = np.round(np.concatenate([[0.05, 0.1, 0.2], np.arange(0.4, 2.61, 0.1)]), 6)


@pytest.fixture(scope="module")
def lcu(tmp_path_factory):
    """The default LCU hull on a coarse mesh, head / beam / following seas, zero speed, via the CSV table."""
    v, f = landing_craft_hull()
    omega, chi, tabs, info = bem.compute_raos(v, f, LCU_1610, omega=OMEGA, headings_deg=[0.0, 60.0, 90.0, 180.0],
                                              speeds=[0.0, 4.0], max_panel_size=2.5)
    path = tmp_path_factory.mktemp("bem") / "lcu.csv"
    bem.write_rao_table(path, omega, chi, tabs, speeds=[0.0, 4.0], header={"test": "coarse LCU"})
    return dict(table=load_rao_table(path), info=info, omega=omega, chi=chi, raw=tabs)


def test_table_round_trip_equals_solution(lcu):
    t, raw = lcu["table"], lcu["raw"]
    for k, U in enumerate([0.0, 4.0]):
        for d in ("heave", "pitch", "roll"):
            got = t(lcu["omega"][None, :], lcu["chi"][:, None], U)[d]
            np.testing.assert_allclose(got, raw[k][d], rtol=1e-7, atol=1e-10)


@pytest.mark.parametrize("chi_deg", [0.0, 45.0, 90.0, 180.0, 270.0])
def test_low_frequency_heave_follows_the_wave(lcu, chi_deg):
    h = lcu["table"](0.05, math.radians(chi_deg), 0.0)["heave"]
    assert abs(h) == pytest.approx(1.0, abs=2e-3) and abs(np.angle(h)) < math.radians(0.5)


def test_low_frequency_pitch_and_roll_follow_the_slope_in_shipsim_convention(lcu):
    """Quasi-static limits through TableRAO.__call__: pitch -> the slope along the ship in head and following
    seas, roll -> the slope across it in beam seas, with ClosedFormRAO's signs (docs/conventions.md). Roll is
    checked on the free body (no keeping springs, whose 30 s period holds sway, and through it roll, below
    0.2 rad/s)."""
    info = lcu["info"]
    free, _ = bem.raos_from_bem(info["bem"], info["hydro"], lcu["omega"], lcu["chi"], 0.0, keeping=False)
    cases = [(lcu["table"], ("pitch",)), (TableRAO(lcu["omega"], lcu["chi"], free), ("pitch", "roll"))]
    cf = ClosedFormRAO(LCU_1610)
    for t, dofs in cases:
        for w in (0.05, 0.1):
            k = w * w / G
            for chi, dof in ((0.0, "pitch"), (math.pi, "pitch"), (math.pi / 2, "roll"), (1.5 * math.pi, "roll")):
                if dof not in dofs:
                    continue
                got = t(w, chi, 0.0)[dof]
                ref = cf(w, chi, 0.0)[dof]
                assert abs(got) == pytest.approx(k, rel=0.05), (w, chi, dof)  # 2.5 m panels: roll 3.6 % low
                assert abs(np.angle(got / ref)) < math.radians(3), (w, chi, dof, got, ref)
        # explicit signs: head seas pitch = -j k (bow down while the slope ahead rises)
        assert np.angle(t(0.1, 0.0, 0.0)["pitch"]) == pytest.approx(-math.pi / 2, abs=0.05)
    # beam seas from starboard: roll = -j k (starboard down a quarter period after the crest)
    assert np.angle(cases[1][0](0.1, math.pi / 2, 0.0)["roll"]) == pytest.approx(-math.pi / 2, abs=0.05)
    assert np.angle(lcu["table"](0.4, math.pi / 2, 0.0)["roll"]) == pytest.approx(-math.pi / 2, abs=0.1)


def test_high_frequency_decay(lcu):
    t = lcu["table"]
    for chi in (0.0, math.pi / 2):
        r = t(np.array([0.4, 2.6, 4.0]), chi, 0.0)
        assert abs(r["heave"][1]) < 0.15 * abs(r["heave"][0]) or abs(r["heave"][1]) < 0.05
        assert abs(r["heave"][2]) < 0.02
        for d in ("pitch", "roll"):
            assert abs(r[d][2]) < 0.01 * 0.4**2 / G * 10


def test_symmetric_hull_in_head_and_following_seas_has_no_lateral_motion(lcu):
    t = lcu["table"]
    for chi in (0.0, math.pi):
        r = t(lcu["omega"], chi, 0.0)
        for d in ("sway", "roll", "yaw"):
            assert np.max(np.abs(r[d])) < 1e-8, d


def test_port_starboard_mirror(lcu):
    t = lcu["table"]
    a = t(lcu["omega"], math.pi / 2, 0.0)
    b = t(lcu["omega"], 1.5 * math.pi, 0.0)
    for d, s in (("surge", 1), ("heave", 1), ("pitch", 1), ("sway", -1), ("roll", -1), ("yaw", -1)):
        np.testing.assert_allclose(b[d], s * a[d], rtol=1e-7, atol=1e-9 * np.abs(a[d]).max(), err_msg=d)


def _peak(t, chi, dof, lo, hi):
    w = np.linspace(lo, hi, 2001)
    return w[np.argmax(np.abs(t(w, chi, 0.0)[dof]))]


def test_natural_frequencies_from_hydrostatics_and_added_mass(lcu):
    info, t = lcu["info"], lcu["table"]
    wr = bem.natural_frequency(info["bem"], info["hydro"], "roll")
    assert info["roll_natural_frequency_rad_s"] == pytest.approx(wr)
    assert _peak(t, math.pi / 2, "roll", 0.6, 2.4) == pytest.approx(wr, rel=0.08)
    wh = bem.natural_frequency(info["bem"], info["hydro"], "heave")
    assert _peak(t, math.pi / 2, "heave", 0.6, 2.4) == pytest.approx(wh, rel=0.15)
    # the roll period is longer than the dry one (added inertia) and close to ShipParticulars' 4.08 s estimate
    assert 2 * math.pi / wr > LCU_1610.roll_natural_period
    assert 2 * math.pi / wr == pytest.approx(4.9, abs=0.4)


def test_viscous_roll_damping_sets_the_resonance_height(lcu):
    """The equivalent linear viscous damping brings the total roll damping at resonance to zeta of critical;
    halving zeta about doubles the resonant roll (a 1-DOF oscillator's peak ~ 1/(2 zeta))."""
    info = lcu["info"]
    bm, hy = info["bem"], info["hydro"]
    bv, wn = bem.viscous_roll_damping(bm, hy, LCU_1610.roll_damping)
    assert bv == pytest.approx(info["viscous_roll_damping_N_m_s"]) and bv > 0
    a, b = bem_solve._coeffs_at(bm, np.array([wn]))
    zeta = (b[0, 3, 3] + bv) / (2 * math.sqrt(hy.stiffness[3, 3] * (hy.mass_matrix[3, 3] + a[0, 3, 3])))
    assert zeta == pytest.approx(LCU_1610.roll_damping, rel=1e-9)
    peaks = []
    for z in (0.10, 0.05):
        vals, _ = bem.raos_from_bem(bm, hy, lcu["omega"], lcu["chi"], 0.0, roll_damping=z)
        peaks.append(abs(TableRAO(lcu["omega"], lcu["chi"], vals)(wn, math.pi / 2, 0.0)["roll"]))
    assert peaks[1] / peaks[0] == pytest.approx(2.0, rel=0.2)


def test_forward_speed_uses_the_encounter_frequency(lcu):
    t = lcu["table"]
    w = lcu["omega"]
    # beam seas: omega_e = omega, the table does not change with speed
    np.testing.assert_allclose(t(w, math.pi / 2, 4.0)["heave"], t(w, math.pi / 2, 0.0)["heave"], rtol=1e-7)
    # bow quartering (chi = 60 deg): the heave resonance moves to a lower wave frequency, at the same encounter
    # frequency as the beam-sea resonance at zero speed (omega_e = omega + omega^2 U cos chi / g)
    w_beam = _peak(t, math.pi / 2, "heave", 0.8, 2.4)
    fine = np.linspace(0.8, 2.4, 1601)
    w_speed = fine[np.argmax(np.abs(t(fine, math.radians(60), 4.0)["heave"]))]
    assert w_speed < 0.9 * w_beam
    assert w_speed + w_speed**2 * 4.0 * 0.5 / G == pytest.approx(w_beam, rel=0.1)
    assert abs(t(0.05, math.radians(60), 4.0)["heave"]) == pytest.approx(1.0, abs=5e-3)


def test_panel_convergence_heave_pitch():
    """Head seas heave and pitch of the LCU on 2.5 m and 1.6 m panels agree within 3 % of their peak."""
    v, f = landing_craft_hull()
    om = np.array([0.5, 0.9, 1.3, 1.7])
    res = []
    for h in (2.5, 1.6):
        _, _, tabs, _ = bem.compute_raos(v, f, LCU_1610, omega=om, headings_deg=[0.0], max_panel_size=h)
        res.append(tabs[0])
    for d in ("heave", "pitch"):
        a, b = res[0][d][0], res[1][d][0]
        assert np.max(np.abs(a - b)) < 0.03 * np.max(np.abs(b)), d


# ------------------------------------------------------------------------------------------ S-175 vs ShipX
def read_veres_re1(path):
    """ShipX/VERES .re1 motion transfer functions -> (speeds, beta_deg, omega, complex [Ns, Nb, Nw, 6]) in VERES
    axes (x aft, y starboard, z up; beta = 0 head seas), rotations in rad/m (PROVENANCE.md)."""
    lines = Path(path).read_text().splitlines()
    i = 9
    nv, nh, nf, nd = map(int, lines[i].split())
    i += 1
    data = np.zeros((nv, nh, nf, nd), complex)
    speeds, betas, omegas = [], [], []
    for iv in range(nv):
        speeds.append(float(lines[i].split()[0]))
        i += 1
        for ih in range(nh):
            b = float(lines[i])
            i += 1
            if iv == 0:
                betas.append(b)
            for jf in range(nf):
                w = float(lines[i])
                i += 1
                if iv == 0 and ih == 0:
                    omegas.append(w)
                for d in range(nd):
                    p = lines[i].split()
                    i += 1
                    data[iv, ih, jf, int(p[0]) - 1] = float(p[1]) + 1j * float(p[2])
    return np.array(speeds), np.array(betas), np.array(omegas), data


S175_SHIP = ShipParticulars(name="S-175 (approximate parametric hull)", length=175.0, beam=25.4, draught=9.5,
                            block_coefficient=0.57, gm=0.996, source="shared/data/s175/input.hyd")


def _s175_compare(h, omega_stride):
    if not (S175 / "input.re1").is_file():
        pytest.skip(f"S-175 reference data not found at {S175}")
    speeds, betas, om_ref, ref = read_veres_re1(S175 / "input.re1")
    ih = int(np.nonzero(betas == 0.0)[0][0])  # head seas, zero speed
    heave_ref, pitch_ref = ref[0, ih, :, 2], -ref[0, ih, :, 4]  # VERES pitch is bow up: shipsim's is bow down
    sel = (om_ref >= 0.2) & (om_ref <= 1.3)
    om = om_ref[sel][::omega_stride]
    # hull from input.hyd: Lpp 175, B 25.4, T 9.5, Cb 0.57, Cw 0.709, Cm 0.966, LCB 2.547 m aft of Lpp/2
    v, f = bem.parametric_hull(175.0, 25.4, 9.5, block_coefficient=0.57, waterplane_coefficient=0.709,
                               midship_coefficient=0.966, lcb=-2.547, max_panel_size=h)
    _, chi, tabs, info = bem.compute_raos(v, f, S175_SHIP, omega=om, headings_deg=[0.0], max_panel_size=h,
                                          rho=1025.0, g=9.81, kg=9.55, radii=(8.331, 42.0, 42.0))
    H = tabs[0]
    # ShipX motions are at (LCG, 0, VCG) = 2.547 m aft of midships, 0.05 m above the waterline
    heave = H["heave"][0] + 2.547 * H["pitch"][0]
    pitch = H["pitch"][0]
    hr = np.interp(om, om_ref, np.abs(heave_ref))
    pr = np.interp(om, om_ref, np.abs(pitch_ref))
    err_h = np.max(np.abs(np.abs(heave) - hr)) / np.abs(heave_ref).max()
    err_p = np.max(np.abs(np.abs(pitch) - pr)) / np.abs(pitch_ref).max()
    low = om <= 0.45  # long waves: phases agree too (crest at the ShipX reference point: factor exp(-j k x_P))
    shift = np.exp(1j * om**2 / 9.81 * 2.547)
    pref = np.interp(om, om_ref, pitch_ref.real) + 1j * np.interp(om, om_ref, pitch_ref.imag)
    dph = np.angle(pitch[low] * shift[low] / pref[low])
    return err_h, err_p, dph, info


def test_s175_head_seas_against_shipx_coarse():
    """Heave and pitch amplitudes in head seas at zero speed within 20 % of the ShipX peak (measured: 12 %, 16 %
    on 10 m panels; the hull is a parametric approximation of the S-175 and ShipX is strip theory)."""
    err_h, err_p, dph, info = _s175_compare(h=10.0, omega_stride=2)
    assert err_h < 0.20 and err_p < 0.20, (err_h, err_p)
    assert np.all(np.abs(dph) < math.radians(8)), np.degrees(dph)


@pytest.mark.slow
def test_s175_head_seas_against_shipx_fine(request):
    if "slow" not in (request.config.getoption("markexpr") or "") and not os.environ.get("SHIPSIM_RUN_SLOW"):
        pytest.skip("slow: run with -m slow or SHIPSIM_RUN_SLOW=1")
    err_h, err_p, dph, info = _s175_compare(h=5.0, omega_stride=1)
    assert err_h < 0.17 and err_p < 0.18, (err_h, err_p)
    assert np.all(np.abs(dph) < math.radians(8)), np.degrees(dph)


# ------------------------------------------------------------------------------------------ cache, package
def test_bem_table_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("SHIPSIM_CACHE_DIR", str(tmp_path))
    assert bem.cache_dir() == tmp_path / "bem"  # its own folder under the cache root, as every cache's
    kw = dict(omega=[0.5, 1.0], headings_deg=[0.0, 90.0], max_panel_size=4.0)
    t1 = bem.bem_table(landing_craft_hull(), LCU_1610, **kw)
    files = list((tmp_path / "bem").glob("bem_*.csv"))
    assert len(files) == 1 and "cache_key" in files[0].read_text()

    def boom(*a, **k):
        raise AssertionError("solved again despite a cached table")
    monkeypatch.setattr(bem_solve, "compute_raos", boom)
    t2 = bem.bem_table(landing_craft_hull(), LCU_1610, **kw)
    np.testing.assert_allclose(t2.values["heave"], t1.values["heave"])
    with pytest.raises(AssertionError, match="solved again"):  # another input -> another key
        bem.bem_table(landing_craft_hull(), LCU_1610, roll_damping=0.05, **kw)


def test_bem_progress_per_frequency_changes_no_bit(tmp_path, monkeypatch):
    """The per-frequency progress of a solve (``progress(done, total)``, what `shipsim rao` shows with an ETA)
    solves the same problems in the same order: every table bit-identical to the solve without it; the calls count
    0 .. Nw + 2 (0 and inf included). A progress callback is not part of the cache key."""
    monkeypatch.setenv("SHIPSIM_CACHE_DIR", str(tmp_path))
    v, f = landing_craft_hull()
    kw = dict(omega=[0.5, 1.0, 1.5], headings_deg=[0.0, 90.0], max_panel_size=4.0)
    _, _, plain, _ = bem.compute_raos(v, f, LCU_1610, **kw)
    calls = []
    _, _, shown, _ = bem.compute_raos(v, f, LCU_1610, progress=lambda d, n: calls.append((d, n)), **kw)
    assert calls == [(i, 5) for i in range(6)]
    for a, b in zip(plain, shown):
        for dof in a:
            assert np.array_equal(a[dof], b[dof]), dof
    t1 = bem.bem_table((v, f), LCU_1610, progress=lambda d, n: None, **kw)
    t2 = bem.bem_table((v, f), LCU_1610, **kw)  # the cache hit: same key with or without a callback
    assert len(list((tmp_path / "bem").glob("bem_*.csv"))) == 1
    assert np.array_equal(t1.values["roll"], t2.values["roll"])
    lo, hi = bem.expected_solve_s(868)
    assert lo == pytest.approx(22.3) and hi == pytest.approx(117.5)
    assert bem.expected_solve_s(2 * 868)[0] == pytest.approx(4 * 22.3)


def test_rao_says_the_expected_time_before_the_solve(monkeypatch, tmp_path, capsys):
    from shipsim.cli import main
    from shipsim.motion.bem import table as bem_tables

    def stop(*a, **k):
        raise RuntimeError("stopped before the solve")

    monkeypatch.setattr(bem_tables, "write_bem_table", stop)
    with pytest.raises(RuntimeError, match="stopped"):
        main(["rao", "--default", "--out", str(tmp_path / "t.csv")])
    out = capsys.readouterr().out  # stdout, with the command's other messages: stderr keeps one-line errors
    assert re.search(r"shipsim: BEM solve: about \d+ panels; expected \d+ s to \d+ (s|min) on 2 cores", out), out


def test_packaged_lcu_table():
    if not bem.DEFAULT_TABLE.is_file():
        pytest.skip("packaged table not generated (python -m shipsim.motion.bem --default)")
    t = load_rao_table(bem.DEFAULT_TABLE)
    text = bem.DEFAULT_TABLE.read_text()
    for key in ("mesh_sha256", "capytaine", "GM_T_m", "KG_m", "radii_of_gyration_m", "roll_damping", "date"):
        assert f"# {key}:" in text
    assert isinstance(t, TableRAO) and t.speed is not None and t.speed[0] == 0.0
    assert np.degrees(t.heading).round(6).tolist() == list(np.arange(0.0, 360.0, 15.0))
    h = t(0.2, np.radians([0.0, 90.0, 180.0]), 0.0)["heave"]
    assert np.all(np.abs(h - 1) < 0.05)
    assert abs(t(0.2, 0.0, 0.0)["roll"]) < 1e-8


def test_rao_default_never_writes_into_an_installed_package(monkeypatch, capsys):
    """Regenerating the default ship's table writes where --out says; without --out only into a source checkout
    (with --overwrite); never into an installed package. Every refusal comes before the solve."""
    from shipsim.cli import main
    from shipsim.motion.bem import table as bem_tables

    before = bem.DEFAULT_TABLE.read_bytes() if bem.DEFAULT_TABLE.is_file() else None
    with monkeypatch.context() as m:
        m.setattr(bem_tables, "source_checkout", lambda: None)  # as from an installed wheel
        assert main(["rao", "--default"]) == 2
        err = capsys.readouterr().err
        assert err.startswith("shipsim: error: --default: give --out") and err.count("\n") == 1, err
        assert main(["rao", "--default", "--out", str(bem.DEFAULT_TABLE), "--overwrite"]) == 2
        assert "is inside the installed shipsim package" in capsys.readouterr().err
        with pytest.raises(ValueError, match="--default: give --out"):
            bem.build_default_table()
    if bem.DEFAULT_TABLE.is_relative_to(REPO):  # the tests run from this checkout (an editable install)
        assert bem.source_checkout() == REPO
        assert bem.table_destination() == bem.DEFAULT_TABLE
        assert main(["rao", "--default"]) == 2  # the checkout's own table: only with --overwrite
        assert "exists; pass --overwrite" in capsys.readouterr().err
    assert (bem.DEFAULT_TABLE.read_bytes() if bem.DEFAULT_TABLE.is_file() else None) == before


def test_rao_default_solves_what_the_packaged_table_was_solved_from(monkeypatch, tmp_path, capsys):
    """`shipsim rao --default --out T` hands the solver the inputs of the packaged table (the LCU 1610 as built at
    full load: its mesh, particulars, mass, KG and radii; build_default_table), not the old box hull; --gm-m
    replaces its KG by that GM and nothing else. (It crashed on radii (None, None, None) before.)"""
    from shipsim.cli import main
    from shipsim.motion.bem import table as bem_tables

    calls = []

    def capture(out, vertices, faces, particulars, **kw):
        calls.append((np.asarray(vertices).copy(), np.asarray(faces).copy(), particulars, kw))
        raise RuntimeError("captured")  # no solve

    monkeypatch.setattr(bem_tables, "write_bem_table", capture)
    with pytest.raises(RuntimeError, match="captured"):
        bem.build_default_table(tmp_path / "ref.csv")
    for extra in ([], ["--gm-m", "2.5"]):
        with pytest.raises(RuntimeError, match="captured"):
            main(["rao", "--default", "--out", str(tmp_path / "t.csv")] + extra)
    (v0, f0, p0, k0), (v1, f1, p1, k1), (v2, f2, p2, k2) = calls
    assert np.array_equal(v0, v1) and np.array_equal(f0, f1) and p1 == p0
    for key in ("mass", "kg", "radii"):
        assert k1[key] == k0[key], key
    assert k1.get("gm") is None
    assert k2["gm"] == 2.5 and k2["kg"] is None and p2.gm == 2.5 and k2["radii"] == k0["radii"]
    assert k2["mass"] == k0["mass"]


# ------------------------------------------------------------------------------------ config, run and CLI
def test_default_run_uses_the_packaged_table_without_capytaine():
    """ship.rao defaults to bem; the default hull and particulars read the packaged table: no solve, no
    Capytaine import (a fresh process, so nothing else has imported it)."""
    code = ("import sys; from shipsim import config; from shipsim.pipeline.build import plan; "
            "from shipsim.resources import example_path; cfg = config.load(example_path('default')); p = plan(cfg); "
            "print(cfg.ship.rao, type(p.rao).__name__, p.rao.source.endswith('lcu1610_bem.csv'), "
            "'capytaine' in sys.modules)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["bem", "TableRAO", "True", "False"]


@pytest.mark.parametrize("ship,msg", [
    ({"rao": "table"}, "ship.rao: 'table' needs ship.rao_table (a CSV file)"),
    ({"rao": "bem", "rao_table": "x.csv"},
     "ship.rao_table: given with ship.rao = 'bem'; give ship.rao: table, or drop rao_table"),
    ({"draught_m": 1.5}, "ship.draught_m: refused for ship.hull = 'lcu1610': the LCU 1610 is built as designed"),
    ({"rao": "bem", "roll_period_s": 5.0}, "ship.roll_period_s: applies to the closed-form RAOs"),
    ({"rao": "strip"}, "ship.rao: must be one of ['bem', 'closed_form', 'table'], got 'strip'"),
])
def test_rao_source_errors(ship, msg):
    from shipsim import config
    from shipsim.errors import ConfigError

    with pytest.raises(ConfigError) as e:
        config.validate({"ship": ship})
    assert str(e.value).startswith(msg)


def test_rao_table_implies_table_source_and_closed_form_takes_particulars():
    from shipsim import config

    assert config.validate({"ship": {"rao_table": "x.csv"}}).ship.rao == "table"
    assert config.validate({"ship": {"hull": "box", "rao": "closed_form", "draught_m": 1.5}}).ship.draught_m == 1.5


def test_bem_run_of_a_user_hull_solves_once_then_hits_the_cache(tmp_path, monkeypatch):
    """A user's hull (ship.hull_mesh) with ship.rao: bem: plan defers the solve (validate stays quick), the motion
    stage solves it, and the next plan finds the cached table (heave -> 1 in long waves)."""
    from shipsim import config
    from shipsim.pipeline import build
    from shipsim.ship.mesh import write_ply

    monkeypatch.setenv("SHIPSIM_CACHE_DIR", str(tmp_path / "cache"))
    # a coarse grid keeps the solve to seconds (the packaged table's grid is tested elsewhere)
    monkeypatch.setattr(bem_solve, "DEFAULT_OMEGA", np.array([0.2, 0.5, 0.8, 1.1, 1.4, 1.8, 2.4]))
    monkeypatch.setattr(bem_solve, "DEFAULT_HEADINGS_DEG", np.array([0.0, 45.0, 90.0, 135.0, 180.0]))
    hull = tmp_path / "barge.ply"
    write_ply(hull, *box((-12.0, -4.0, -1.5), (12.0, 4.0, 2.0)))
    cfg = config.validate({"ship": {"hull_mesh": str(hull), "speed_kn": 0.0}, "duration_s": 0.5,
                           "motion": {"num_frequencies": 20}})
    p = build.plan(cfg)
    assert isinstance(p.rao, build.PendingBEM)
    with pytest.warns(RuntimeWarning, match="clipped"):
        model = build.build_motion(p)
    assert np.all(np.isfinite(model.coef))
    tables = list((tmp_path / "cache" / "bem").glob("bem_*.csv"))
    assert len(tables) == 1
    # at 11 kn in following seas (w_e -> 0) the keeping-spring surge of this barge passes 10 m/m: clipped, and the
    # table says so in its provenance header
    assert "# clipped: surge at 5.66 m/s" in tables[0].read_text()
    p2 = build.plan(cfg)
    assert isinstance(p2.rao, TableRAO)
    assert abs(p2.rao(np.array([0.2]), 0.0, 0.0)["heave"][0] - 1) < 0.05


def _cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "shipsim", *args], capture_output=True, text=True, cwd=cwd)


def test_cli_rao_writes_a_table_and_refuses_bad_input(tmp_path):
    from shipsim.ship.mesh import write_ply

    hull = tmp_path / "barge.ply"
    write_ply(hull, *box((-12.0, -4.0, -1.5), (12.0, 4.0, 2.0)))
    out = tmp_path / "barge_rao.csv"
    r = _cli("rao", "--mesh", str(hull), "--out", str(out), "--speeds-kn", "0", "--max-panel-size", "3",
             cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "wrote" in r.stdout and "roll natural period" in r.stdout
    t = load_rao_table(out)
    h = t(np.array([0.2, 3.0]), np.radians([0.0, 0.0]), 0.0)
    assert abs(h["heave"][0] - 1) < 0.05 and abs(h["heave"][1]) < 0.2
    assert out.read_text().startswith("#")  # the provenance header
    assert not list(tmp_path.glob(".*.tmp"))
    for args, msg in [
        (("rao", "--mesh", str(hull), "--out", str(out)), f"{out}: exists; pass --overwrite to replace it"),
        (("rao", "--mesh", str(tmp_path / "nope.ply"), "--out", str(tmp_path / "a.csv")), "nope.ply: file not found"),
        (("rao", "--mesh", str(hull)), "--out: required"),
        (("rao", "--mesh", str(hull), "--out", str(tmp_path / "b.csv"), "--speeds-kn", "5,x"),
         "--speeds-kn: must be comma-separated numbers, got '5,x'"),
        (("rao", "--mesh", str(hull), "--out", str(tmp_path / "b.csv"), "--gm-m", "-1"),
         "--gm-m: must be a number > 0, got -1.0"),
    ]:
        r = _cli(*args, cwd=tmp_path)
        assert r.returncode == 2 and r.stderr.count("\n") == 1 and msg in r.stderr, (args, r.stderr)
        assert "Traceback" not in r.stderr


def test_a_run_that_needs_a_bem_solve_says_so_first(tmp_path, monkeypatch, capsys):
    """A changed GM makes the run solve the hull's RAOs before its first pulse: `shipsim validate` says so with
    the expected time, `shipsim run` says the expected time before the solve and hands it a per-frequency progress
    callback (the solve itself replaced here by the packaged table: the messages are what is tested)."""
    from shipsim.cli import main
    from shipsim.motion.bem import table as bem_tables

    monkeypatch.setenv("SHIPSIM_CACHE_DIR", str(tmp_path / "cache"))
    seen = []

    def fake_bem_table(mesh, particulars, progress=None, **kw):
        seen.append(progress)
        if progress is not None:
            for i in range(4):
                progress(i, 3)
        return bem.default_table()

    monkeypatch.setattr(bem_tables, "bem_table", fake_bem_table)
    monkeypatch.setattr(bem, "bem_table", fake_bem_table)
    sc = tmp_path / "gm.yaml"
    sc.write_text("duration_s: 0.2\nship: {gm_m: 3.5}\noutputs: {figures: false}\n")
    assert main(["validate", str(sc)]) == 0
    out = capsys.readouterr().out
    assert re.search(r"RAOs: a BEM solve of about \d+ panels runs before the first pulse \(expected \d+ s to "
                     r"\d+ (s|min) on 2 cores", out), out
    assert main(["run", str(sc), "--out", str(tmp_path / "o")]) == 0
    err = capsys.readouterr().err
    assert "shipsim: BEM solve of the hull's RAOs (cached for later runs): about" in err, err
    assert len(seen) == 1 and callable(seen[0])
    assert main(["run", str(sc), "--out", str(tmp_path / "q"), "--quiet"]) == 0
    assert "BEM solve" not in capsys.readouterr().err
