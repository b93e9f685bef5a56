"""The S-175 container ship: its hull from the published ShipX offsets, its hydrostatics against ShipX's own, and the
BEM (zero speed, head and beam seas) against the ShipX/VERES strip-theory RAOs and the natural periods of
``../shared/data/s175/PROVENANCE.md``. The data are read from there, never copied into the project."""

import math
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from shipsim.motion.veres import read_re1
from shipsim.ship.hydrostatics import hydrostatics
from shipsim.ship.offsets import mgf_hull, read_mgf

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "s175"
pytestmark = pytest.mark.skipif(not (DATA / "s175.mgf").is_file(), reason=f"{DATA} not present")

# input.hyd (ShipX data check) and PROVENANCE.md: the loading of the table
RHO, G_RE1 = 1025.0, 9.8100004
DRAUGHT, KG = 9.5, 9.55
MASS = 24_609_620.0  # kg: input.hyd's calculated displacement 24609.62 t
RADII = (8.331, 42.0, 42.0)  # k_xx, k_yy, k_zz about G [m] (input.hyd r44, r55, r66)
#: undamped natural periods [s] of PROVENANCE.md (MSS-Capytaine's solve of the same hull and loading)
PERIODS = {"heave": 7.556, "roll": 18.014, "pitch": 7.090}


def _has_capytaine():
    import importlib.util

    return importlib.util.find_spec("capytaine") is not None


needs_bem = pytest.mark.skipif(not _has_capytaine(), reason="needs Capytaine")


@pytest.fixture(scope="module")
def hull():
    return mgf_hull(DATA / "s175.mgf", DRAUGHT)


def test_mgf_reader_reads_the_published_offsets():
    h = read_mgf(DATA / "s175.mgf")
    assert h.name == "S175" and h.lpp == 175.0 and len(h.sections) == 24
    s24, s1 = h.sections[0], h.sections[-1]
    assert (s24.number, s24.x, len(s24.half_breadth)) == (24, -87.5, 15)  # forward perpendicular (x aft!)
    assert s1.number == 1 and abs(s1.x - 89.1625) < 1e-4 and abs(s1.height[-1] - 9.02) < 1e-6  # counter
    assert max(s.half_breadth.max() for s in h.sections) == pytest.approx(12.7, abs=1e-6)  # B / 2 = 12.7 m


def test_mgf_reader_refuses_a_malformed_file(tmp_path):
    bad = tmp_path / "bad.mgf"
    bad.write_text("X\n\n\n\n175.0\n24\n-87.5\n3\n0.1 11.0\nfoo bar\n")
    with pytest.raises(ValueError, match=r"bad\.mgf: line 10: expected 'half-breadth height' of section 24"):
        read_mgf(bad)


def test_s175_mesh_is_closed_and_outward(hull):
    v, f = hull
    edges = Counter((a, b) for t in f for a, b in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0])))
    assert all(c == 1 and edges.get((b, a)) == 1 for (a, b), c in edges.items())  # closed, consistently oriented
    assert v[:, 0].max() == pytest.approx(87.5) and v[:, 0].min() == pytest.approx(-89.1625)  # body x forward
    assert v[:, 2].min() == pytest.approx(-DRAUGHT) and v[:, 2].max() == pytest.approx(11.0 - DRAUGHT)


def test_s175_hydrostatics_against_shipx(hull):
    """The lofted hull against ShipX's own data check of the same offsets (input.hyd): displacement 24609.62 t,
    LCB 84.953 m from the aft perpendicular, KB 5.207 m, Cb 0.569, Cw 0.709, GM_T 0.996 m, GM_L 204.4 m."""
    v, f = hull
    h = hydrostatics(v, f, rho=RHO, g=G_RE1, kg=KG, radii=RADII)
    assert abs(h.volume * RHO / 1e3 / 24609.62 - 1) < 0.005  # 24552 t: -0.23 %
    assert abs((87.5 + h.centre_of_buoyancy[0]) - 84.953) < 0.1  # LCB from the AP (x aft = -x body)
    assert abs((h.centre_of_buoyancy[2] + DRAUGHT) - 5.207) < 0.05
    assert abs(h.volume / (175.0 * 25.4 * DRAUGHT) - 0.569) < 0.005
    assert abs(h.waterplane_area / (175.0 * 25.4) - 0.709) < 0.005
    assert abs(h.gm_t - 0.996) < 0.02 and abs(h.gm_l / 204.436 - 1) < 0.04


def test_veres_reader():
    r = read_re1(DATA / "input.re1")
    assert r.values.shape == (5, 19, 36, 6)
    assert (r.lpp, r.beam, r.draught, r.vcg) == pytest.approx((175.0, 25.4, 9.5, 9.55))
    assert r.speeds[0] == 0 and r.headings_deg[0] == 0 and r.headings_deg[9] == 90
    # long waves: heave follows the surface, pitch the wave slope k = w^2 / g (rad per metre of amplitude)
    w0 = r.omega[0]
    assert abs(r.amplitude(3, 0.0)[0] - 1) < 2e-3 and abs(r.amplitude(5, 0.0)[0] / (w0 * w0 / r.g) - 1) < 0.03


@needs_bem
def test_s175_natural_periods_quick(hull):
    """Undamped natural periods (sqrt(C / (M + A(w))), uncoupled) on a coarse mesh near the resonances: within 5 % of
    PROVENANCE.md's heave 7.556 s, roll 18.014 s, pitch 7.090 s (found 7.4, 18.0, 7.2 s)."""
    from shipsim.motion.bem import solve

    v, f = hull
    omega = np.array([0.32, 0.34, 0.36, 0.38, 0.80, 0.83, 0.86, 0.89, 0.92])
    wv, wf = solve.wetted_hull(v, f, 12.0)
    hy = hydrostatics(wv, wf, rho=RHO, g=G_RE1, mass=MASS, kg=KG, radii=RADII)
    bem = solve.solve_bem(wv, wf, omega, np.array([math.pi]), rho=RHO, g=G_RE1)
    for dof, ref in PERIODS.items():
        t = 2 * math.pi / solve.natural_frequency(bem, hy, dof)
        assert abs(t / ref - 1) < 0.05, (dof, t, ref)
    # the LCU's radii on this hull (what `shipsim rao --mesh` gave every hull): the pitch period far off
    lcu = hydrostatics(wv, wf, rho=RHO, g=G_RE1, mass=MASS, kg=KG, radii=(3.52, 9.75, 9.75))
    t_lcu = 2 * math.pi / solve.natural_frequency(bem, lcu, "pitch")
    assert abs(t_lcu / PERIODS["pitch"] - 1) > 0.35  # 4.09 s: -42 %


@pytest.fixture(scope="module")
def s175_bem(hull):
    from shipsim.motion.bem import solve
    from shipsim.motion.rao import LCU_1610

    r = read_re1(DATA / "input.re1")
    sel = (r.omega >= 0.2) & (r.omega <= 1.6)
    v, f = hull
    omega, chi, tabs, info = solve.compute_raos(v, f, LCU_1610, omega=r.omega[sel], headings_deg=[0.0, 90.0],
                                                speeds=[0.0], max_panel_size=8.0, rho=RHO, g=r.g, mass=MASS, kg=KG,
                                                radii=RADII)
    return r, sel, np.degrees(chi), tabs[0], info


@needs_bem
@pytest.mark.slow
@pytest.mark.parametrize("heading, dof, k, tol_curve", [(0.0, "heave", 3, 0.15), (0.0, "pitch", 5, 0.20),
                                                        (90.0, "heave", 3, 0.05), (90.0, "pitch", 5, 0.05)])
def test_s175_raos_against_shipx(s175_bem, heading, dof, k, tol_curve):
    """Zero speed, head (chi = beta = 0) and beam (90 deg) seas, amplitudes at the ShipX frequencies 0.2-1.6 rad/s
    (8 m panels, 1400 + 86 lid, ~100 s). Peaks within 10 % of the table's (found: head heave 0.986 / 0.988, head
    pitch 0.0200 / 0.0211 rad/m (-5 %), beam heave 1.425 / 1.401 (+1.7 %), beam pitch 0.00751 / 0.00751 rad/m) at the
    same frequency within one table step. Along the curve the 3-D BEM and the 2-D strip theory differ most at the
    head-sea cancellation frequencies (heave 0.10 at 0.63-0.66 rad/s, 12 % of the peak; pitch 0.0037 at 0.785
    rad/s, 18 %): bounded there by ``tol_curve`` of the peak."""
    r, sel, deg, tab, _ = s175_bem
    ih = int(np.argmin(np.abs(deg - heading)))
    got = np.abs(tab[dof][ih])
    ref_all = r.amplitude(k, heading)
    ref = ref_all[sel]
    peak = ref_all.max()
    assert abs(got.max() - ref.max()) <= 0.10 * peak, (got.max(), ref.max())
    if ref.argmax() > 0:  # a resonance peak inside the band (beam seas): at the same frequency
        assert abs(int(got.argmax()) - int(ref.argmax())) <= 1
    assert np.max(np.abs(got - ref)) <= tol_curve * peak


@needs_bem
@pytest.mark.slow
def test_s175_heave_resonance_hump_in_head_seas(s175_bem):
    """Head-sea heave above the cancellation: the resonance hump of ShipX, 0.353 at 0.838 rad/s, against the BEM's
    (0.311, -12 %: the largest difference found; 3-D end effects at L/B = 6.9 that strip theory leaves out)."""
    r, sel, deg, tab, _ = s175_bem
    om = r.omega[sel]
    band = (om > 0.7) & (om < 1.0)
    got = np.abs(tab["heave"][int(np.argmin(np.abs(deg)))])[band].max()
    ref = r.amplitude(3, 0.0)[sel][band].max()
    assert abs(got / ref - 1) < 0.15, (got, ref)


# -- shipsim rao --mesh: the hull's own mass properties -----------------------------------------------------------
@needs_bem
def test_cli_rao_uses_the_hulls_own_mass_properties(hull, tmp_path, monkeypatch, capsys):
    from shipsim.cli import main
    from shipsim.motion.bem import read_provenance, solve
    from shipsim.ship.mesh import write_ply

    monkeypatch.setattr(solve, "DEFAULT_OMEGA", np.array([0.84]))
    monkeypatch.setattr(solve, "DEFAULT_HEADINGS_DEG", np.array([0.0]))
    ply = tmp_path / "s175.ply"
    write_ply(ply, *hull)
    props = tmp_path / "s175.yaml"
    props.write_text(f"mass_kg: {MASS}\nkg_m: {KG}\nkxx_m: 8.331\nkyy_m: 42.0\nkzz_m: 42.0\n")
    base = ["rao", "--mesh", str(ply), "--speeds-kn", "0", "--max-panel-size", "16"]
    assert main(base + ["--out", str(tmp_path / "a.csv"), "--mass-properties", str(props)]) == 0
    pa = read_provenance(tmp_path / "a.csv")
    assert pa["radii_of_gyration_m"].startswith("k_xx 8.331, k_yy 42, k_zz 42")
    assert abs(float(pa["mass_kg"]) / MASS - 1) < 1e-5 and abs(float(pa["KG_m"]) - KG) < 1e-4  # %.6g
    assert abs(float(pa["GM_T_m"]) - 0.996) < 0.03  # the hull's own GM from its KG
    out = capsys.readouterr().out
    assert "k_yy 42 m" in out and "given:" in out
    # options give the same; nothing given: the hull's own 0.40 B, 0.25 L (never the LCU's 3.52 m, 9.75 m)
    assert main(base + ["--out", str(tmp_path / "b.csv"), "--mass-kg", str(MASS), "--kg-m", str(KG), "--kxx-m",
                        "8.331", "--kyy-m", "42", "--kzz-m", "42"]) == 0
    assert read_provenance(tmp_path / "b.csv")["radii_of_gyration_m"] == pa["radii_of_gyration_m"]
    assert main(base + ["--out", str(tmp_path / "c.csv"), "--kg-m", str(KG)]) == 0
    pc = read_provenance(tmp_path / "c.csv")["radii_of_gyration_m"]
    k = [float(x.split()[1]) for x in pc.split(" (")[0].split(", ")]
    assert abs(k[0] - 0.40 * 25.4) < 0.01 and abs(k[1] - 0.25 * 176.66) < 0.5 and abs(k[2] - k[1]) < 1e-9


@pytest.mark.parametrize("extra, msg", [
    (["--kyy-m", "-3"], "--kyy-m: must be a number > 0, got -3.0"),
    (["--kg-m", "9", "--gm-m", "1"], "--kg-m: give the height of G as KG or as GM (--gm-m), not both"),
    (["--mass-properties", "{props}", "--kxx-m", "8"], "--kxx-m: also given as {props}: kxx_m; give it once"),
    (["--mass-properties", "{bad}"], "--mass-properties {bad}: unknown key 'k_yy'"),
    (["--mass-properties", "{neg}"], "--mass-properties {neg}: mass_kg: must be a number > 0, got -1"),
    (["--mass-properties", "{missing}"], "--mass-properties {missing}: mass-properties file not found"),
])
def test_cli_rao_refuses_bad_mass_properties(tmp_path, capsys, extra, msg):
    from shipsim.cli import main
    from shipsim.ship.hull import box
    from shipsim.ship.mesh import write_ply

    ply = tmp_path / "b.ply"
    write_ply(ply, *box((-12.0, -4.0, -1.5), (12.0, 4.0, 2.0)))
    files = {"props": tmp_path / "p.yaml", "bad": tmp_path / "bad.yaml", "neg": tmp_path / "neg.yaml",
             "missing": tmp_path / "none.yaml"}
    files["props"].write_text("kxx_m: 3.0\n")
    files["bad"].write_text("k_yy: 3.0\n")
    files["neg"].write_text("mass_kg: -1\n")
    extra = [e.format(**files) for e in extra]
    if not _has_capytaine():
        pytest.skip("shipsim rao needs Capytaine")
    assert main(["rao", "--mesh", str(ply), "--out", str(tmp_path / "x.csv"), *extra]) == 2
    err = capsys.readouterr().err
    assert msg.format(**files) in err and err.count("\n") == 1, err
    assert not (tmp_path / "x.csv").exists()
