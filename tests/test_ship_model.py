"""The ship model (shipsim.ship.model): the LCU 1610 as built against its published particulars, its equilibrium,
its weight estimate, the one-hull rule across the models of a run, the hull choices of ship.hull, and shipsim ship.

Published numbers (docs/ship-model.md): LOA 41.1 m, LBP 134 ft, beam 29 ft, depth 8 ft, bulwark 12.5 ft, full
load 375 LT at drafts 3.92 ft / 7.13 ft, light 200 LT, radar 20.63 ft and mast 34.13 ft above the waterline."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from shipsim import config
from shipsim.errors import ConfigError
from shipsim.ship import model as M
from shipsim.ship.hydrostatics import hydrostatics

FT = 0.3048
LT = 1016.0469088


@pytest.fixture(scope="module")
def lcu():
    return M.lcu1610("full")


def test_full_load_matches_the_published_particulars(lcu):
    s = lcu.summary()
    assert s["mass_kg"] == pytest.approx(375 * LT, rel=1e-9)
    assert s["volume_m3"] == pytest.approx(375 * LT / 1025.0, rel=0.01)  # 371.7 m^3 within 1 %
    assert s["volume_m3"] == pytest.approx(371.7, rel=0.01)
    assert lcu.draft_fwd == pytest.approx(3.92 * FT, abs=0.02)
    assert lcu.draft_aft == pytest.approx(7.13 * FT, abs=0.02)
    assert s["lcb_m"] == pytest.approx(s["lcg_m"], abs=1e-6)  # the equilibrium: B under G
    v, _ = lcu.mesh()
    assert np.ptp(v[:, 0]) == pytest.approx(41.1, abs=0.05)  # LOA, the ramp's top to the transom
    assert np.ptp(v[:, 1]) == pytest.approx(29 * FT, abs=1e-3)
    assert v[:, 2].max() == pytest.approx(34.13 * FT, abs=0.02)  # mast top above the waterline
    radar = lcu.parts[[p.name for p in lcu.parts].index("radar")].vertices
    assert radar[:, 2].max() == pytest.approx(20.63 * FT, abs=0.02)
    # depth and bulwark above the baseline, at midships
    hull = lcu.parts[0].vertices
    base = M.from_body(hull, lcu.info["baseline_below_wl_at_g_m"], 0.0)  # only heights are compared below
    assert np.ptp(M.from_body(hull, 0.0, (lcu.draft_aft - lcu.draft_fwd) / lcu.lbp)[:, 2]) == \
        pytest.approx(8 * FT, abs=1e-3)
    bw = lcu.parts[1].vertices
    zb = M.from_body(np.concatenate([hull, bw]), 0.0, (lcu.draft_aft - lcu.draft_fwd) / lcu.lbp)[:, 2]
    assert np.ptp(zb) == pytest.approx(12.5 * FT, abs=1e-3)
    assert base.shape == hull.shape


def test_gm_comes_from_the_hulls_own_hydrostatics(lcu):
    h = lcu.hydro
    s = lcu.summary()
    assert s["gm_t_m"] == pytest.approx(s["kb_m"] + s["bm_t_m"] - s["kg_m"], abs=1e-6)
    # the waterplane of a vertical-sided, flat-bottomed hull is a rectangle: BM_T = B^3 L_wl / 12 / V
    lwl, bwl = lcu.waterline_extent()
    assert h.bm_t == pytest.approx(bwl ** 3 * lwl / 12 / h.volume, rel=2e-3)
    # KG from the weight estimate, independently summed
    items = M.lcu_weights("full")
    kg = sum(it.mass * it.centre[2] for it in items) / sum(it.mass for it in items)
    assert s["kg_m"] == pytest.approx(kg, abs=0.01)
    assert 2.0 < s["gm_t_m"] < 6.0 and 0.25 * 8.84 < s["k_xx_m"] < 0.45 * 8.84 and 0.2 * 41 < s["k_yy_m"] < 0.3 * 41
    part = lcu.particulars()
    assert part.gm == pytest.approx(h.gm_t) and part.draught == pytest.approx(lcu.draft_mean)
    assert part.block_coefficient == pytest.approx(h.volume / (lwl * bwl * lcu.draft_mean))


def test_light_loading():
    m = M.lcu1610("light")
    assert m.mass == pytest.approx(200 * LT)
    assert m.hydro.volume == pytest.approx(200 * LT / 1025.0, rel=1e-6)
    assert m.draft_mean < M.lcu1610("full").draft_mean
    assert m.summary()["lcb_m"] == pytest.approx(m.summary()["lcg_m"], abs=1e-6)


def test_fitted_numbers_rederived():
    """The two fitted numbers: the stern run gives the published volume at the published drafts; the cargo's
    longitudinal centre gives the published trim at that volume."""
    P = {k: v[0] for k, v in M.LCU_PARTICULARS.items()}
    L, tf, ta = P["lbp_m"], P["draft_fwd_m"], P["draft_aft_m"]

    def volume(run):
        old = M.LCU_PARTICULARS["stern_run_m"]
        M.LCU_PARTICULARS["stern_run_m"] = (run, old[1])
        try:
            v, f = M.combine([(p.vertices, p.faces) for p in M.lcu_parts()])
        finally:
            M.LCU_PARTICULARS["stern_run_m"] = old
        return hydrostatics(M.to_body(v, (tf + ta) / 2, (ta - tf) / L), f).volume

    run = brentq(lambda r: volume(r) - P["full_load_kg"] / 1025.0, 5, 30, xtol=1e-4)
    assert run == pytest.approx(P["stern_run_m"], abs=0.01)
    v, f = M.combine([(p.vertices, p.faces) for p in M.lcu_parts()])
    wet = M.to_body(v, (tf + ta) / 2, (ta - tf) / L)
    lcb = hydrostatics(wet, f).centre_of_buoyancy[0]
    items = M.lcu_weights("full")
    cargo = next(it for it in items if it.name == "cargo")
    rest = [it for it in items if it.name != "cargo"]
    # LCG (body frame, along the trimmed waterline) = LCB: solve for the cargo's x
    tm, tr = (tf + ta) / 2, (ta - tf) / L

    def lcg(x):
        cs = np.array([it.centre for it in rest] + [(x, 0.0, cargo.centre[2])])
        ms = np.array([it.mass for it in rest] + [cargo.mass])
        return M.to_body(((ms[:, None] * cs).sum(0) / ms.sum())[None, :], tm, tr)[0, 0]

    x = brentq(lambda x: lcg(x) - lcb, -10, 10)
    assert x == pytest.approx(M.LCU_CARGO_X, abs=0.01)


def test_equilibrium_solver_on_a_box():
    v, f = M.box((-10, -2, 0), (10, 2, 3))
    mass = 1025.0 * 20 * 4 * 1.2
    tm, tr = M.float_hull(v, f, mass, (0.0, 0.0, 1.0))
    assert tm == pytest.approx(1.2, abs=1e-6) and tr == pytest.approx(0.0, abs=1e-9)
    tm, tr = M.float_hull(v, f, mass, (1.0, 0.0, 1.0))  # G forward: trim by the bow
    assert tr < 0
    vb = M.to_body(v, tm, tr)
    h = hydrostatics(vb, f)
    assert h.volume * 1025.0 == pytest.approx(mass, rel=1e-6)
    assert h.centre_of_buoyancy[0] == pytest.approx(M.to_body(np.array([[1.0, 0, 1.0]]), tm, tr)[0, 0], abs=1e-5)


def test_the_packaged_files_are_the_model(lcu):
    from shipsim.motion import bem
    from shipsim.resources import mesh_path
    from shipsim.ship.mesh import read_mesh

    v, f = read_mesh(mesh_path("lcu1610.ply"))
    mv, mf = lcu.mesh()
    np.testing.assert_array_equal(v, mv)
    np.testing.assert_array_equal(f, mf)
    prov = bem.read_provenance(bem.DEFAULT_TABLE)
    assert prov["mesh_sha256"] == bem.mesh_sha256(mv, mf)
    assert float(prov["mass_kg"]) == pytest.approx(lcu.mass, rel=1e-5)
    assert float(prov["GM_T_m"]) == pytest.approx(lcu.hydro.gm_t, rel=1e-5)
    assert float(prov["volume_m3"]) == pytest.approx(lcu.hydro.volume, rel=1e-5)
    k = [float(x.strip(" ,")) for x in prov["radii_of_gyration_m"].replace("k_xx", "").replace("k_yy", "")
         .replace("k_zz", "").replace("(about G)", "").split(",")]
    np.testing.assert_allclose(k, lcu.radii, rtol=1e-3)


def test_default_run_is_one_ship(lcu):
    """The plan of the default scenario: the BEM table, the po/Sionna hull file, the closed-form particulars and
    the points all describe the LCU as built."""
    from shipsim.motion import bem
    from shipsim.pipeline import build
    from shipsim.resources import mesh_path

    p = build.plan(config.validate({"duration_s": 0.02}))
    assert p.rao is bem.default_table()
    assert p.backend.context.hull_mesh == str(mesh_path("lcu1610.ply"))
    assert p.particulars.gm == pytest.approx(lcu.hydro.gm_t)
    v, _ = lcu.mesh()
    pos = p.scatterers.positions
    assert np.all(pos.min(0) >= v.min(0) - 1e-6) and np.all(pos.max(0) <= v.max(0) + 1e-6)
    assert np.all(pos[:, 2] >= -1e-9)  # derived from the plates above the water
    labels = {lab.split(":")[-1] for lab in p.scatterers.labels}
    assert {"edge", "corner", "dihedral", "mast_top"} <= labels


def test_changing_a_particular_refuses_or_rebuilds():
    with pytest.raises(ConfigError, match="ship.length_m: refused for ship.hull = 'lcu1610'"):
        config.validate({"ship": {"length_m": 60}})
    with pytest.raises(ConfigError, match="ship.block_coefficient"):
        config.validate({"ship": {"hull": "box", "block_coefficient": 0.6}})
    with pytest.raises(ConfigError, match="ship.loading"):
        config.validate({"ship": {"hull": "box", "loading": "light"}})
    with pytest.raises(ConfigError, match="ship.scatterers"):
        config.validate({"ship": {"hull": "wigley", "scatterers": "lcu1610"}})
    # the box is rebuilt: mesh, points, particulars and BEM inputs of the 60 m box
    from shipsim.pipeline import build

    cfg = config.validate({"ship": {"hull": "box", "length_m": 60.0, "rao": "closed_form"}, "duration_s": 0.02})
    m = build.build_hull(cfg.ship)
    v, _ = m.mesh()
    assert np.ptp(v[:, 0]) == pytest.approx(62.0 + 1.1 - 2.0, abs=1e-6)
    p = build.plan(cfg)
    assert p.particulars.length == pytest.approx(60.0)
    assert np.ptp(p.scatterers.positions[:, 0]) > 55.0
    # GM: the centre of gravity moves, every model follows
    g = build.build_hull(config.validate({"ship": {"gm_m": 2.5}}).ship)
    assert g.hydro.gm_t == pytest.approx(2.5, abs=1e-9) and g.particulars().gm == pytest.approx(2.5)
    assert g.bem_inputs()["kg"] != pytest.approx(M.lcu1610().bem_inputs()["kg"])


PATROL = {
    "hull": "parametric", "rao": "closed_form",
    "parametric": {"name": "patrol boat", "length_m": 30.0, "beam_m": 6.5, "draught_m": 1.6, "depth_m": 3.4,
                   "block_coefficient": 0.5, "section": "vee", "deadrise_deg": 12, "bow": "raked",
                   "stern": "transom", "kg_m": 2.4,
                   "superstructure": [{"name": "wheelhouse", "x_m": 2.0, "z_m": 3.4, "length_m": 8.0,
                                       "width_m": 5.0, "height_m": 2.4}],
                   "mast": {"x_m": 0.0, "top_m": 11.0}},
}


def test_a_parametric_ship_in_twenty_lines():
    from shipsim.pipeline import build

    cfg = config.validate({"ship": PATROL, "duration_s": 0.02})
    m = build.build_hull(cfg.ship)
    h = m.hydro
    assert h.volume / (30.0 * 6.5 * 1.6) == pytest.approx(0.5, rel=0.01)  # the requested C_B
    assert m.draft_fwd == pytest.approx(1.6, abs=0.02) and m.draft_aft == pytest.approx(1.6, abs=0.02)
    p = build.plan(cfg)
    lwl, bwl = m.waterline_extent()
    assert p.particulars.length == pytest.approx(lwl) and p.particulars.gm == pytest.approx(h.gm_t)
    assert p.particulars.gm == pytest.approx(h.kg if False else m.summary()["gm_t_m"])
    v, _ = m.mesh()
    assert v[:, 2].max() == pytest.approx(11.0 - 1.6, abs=0.02)
    assert any(lab.startswith("wheelhouse:") for lab in p.scatterers.labels)
    assert any(lab == "mast_top" for lab in p.scatterers.labels)


def test_wigley_hull():
    m = M.wigley()
    assert m.hydro.volume == pytest.approx(4 / 9 * 40 * 4 * 2.5, rel=0.01)


def test_s175_from_its_offsets():
    if not M.S175_MGF.resolve().is_file():
        pytest.skip("the shared S-175 offsets are not beside this checkout")
    m = M.s175()
    assert m.hydro.volume == pytest.approx(24609.62 / 1.025, rel=0.01)
    assert m.draft_mean == pytest.approx(9.5, abs=0.1)
    assert abs(m.trim) < 0.3


def test_shipsim_ship_prints_the_particulars(capsys, lcu):
    from shipsim.cli import main

    assert main(["ship"]) == 0
    out = capsys.readouterr().out
    s = lcu.summary()
    assert f"{s['volume_m3']:.1f} m^3" in out and f"{s['draft_fwd_m']:.3f} m" in out
    assert f"{s['gm_t_m']:.3f} m" in out and f"{s['kg_m']:.3f} m" in out and "381.0 t" in out
    assert main(["ship", "default"]) == 0
