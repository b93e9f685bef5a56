"""Sionna RT backend (LLVM variant): four-path analytic check, free-space equivalence, zero recompiles, scene,
the deterministic flat sea, and the paths via a wall that only a ray tracer finds.

These need the 'rt' extra. They are skipped only outside CI when Sionna is not installed; in CI (CI=true) a
missing or broken ray tracer fails them.
"""

import math
import os

import numpy as np
import pytest

pytestmark = pytest.mark.rt

try:
    from shipsim.rt.llvm import init_mitsuba

    init_mitsuba()
    HAVE_RT = True
    WHY = ""
except Exception as e:  # noqa: BLE001
    HAVE_RT, WHY = False, str(e)

if not HAVE_RT:
    if os.environ.get("CI"):
        raise RuntimeError(f"Sionna RT backend unavailable in CI: {WHY}")
    pytest.skip(f"Sionna RT not available: {WHY}", allow_module_level=True)

from shipsim import config, scenario  # noqa: E402
from shipsim.backends.base import BackendContext, PoseBlock, apply_rules  # noqa: E402
from shipsim.backends.image_method import ImageMethodBackend  # noqa: E402
from shipsim.pipeline.build import plan  # noqa: E402
from shipsim.resources import scene_path  # noqa: E402
from shipsim.backends.sionna import SionnaBackend  # noqa: E402
from shipsim.ship.kinematics import rotation_matrices  # noqa: E402


class _Setup:
    """A validated config's plan; ``paths(backend, ...)`` = backend paths with the shared rules applied."""

    def __init__(self, cfg, scat=None):
        self.cfg = cfg
        self.plan = plan(cfg)
        self.radar = self.plan.radar
        self.scat = scat if scat is not None else self.plan.scatterers
        self.ctx = BackendContext(radar=self.radar, scatterers=self.scat, sea=self.plan.sea, options=cfg.sionna)

    def paths(self, be, t, pos, vel, ref, R):
        b = PoseBlock(t, pos, vel, ref, np.zeros_like(ref), R)
        return apply_rules(be.paths(b), b, self.scat, self.radar.position)


def _poses(scat, n, seed=0, heave=0.3):
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 500.0
    roll = np.radians(rng.uniform(-4, 4, n))
    pitch = np.radians(rng.uniform(-2, 2, n))
    R = rotation_matrices(roll, pitch, np.full(n, math.radians(45)) + np.radians(rng.uniform(-1, 1, n)))
    ref = np.stack([5000 + 1.8 * t, 1.8 * t, heave + 0.1 * rng.standard_normal(n)], 1)
    pos = ref[:, None, :] + np.einsum("tij,nj->tni", R, scat.positions)
    vel = np.tile(np.array([1.8, 1.8, 0.0]), (n, len(scat), 1))
    return t, pos, vel, ref, R


@pytest.fixture(scope="module")
def sea_setup():
    # Sionna's own sampled sea paths (sea_paths: traced), checked against the image method
    su = _Setup(config.validate({"backend": "sionna", "sea": {"reflect": True}, "sionna": {"sea_paths": "traced"}}))
    return su, su.radar, su.scat, SionnaBackend(su.ctx)


def test_four_paths_match_image_method(sea_setup):
    su, radar, scat, be = sea_setup
    t, pos, vel, ref, R = _poses(scat, 4)
    pt = su.paths(be, t, pos, vel, ref, R)
    im = su.paths(ImageMethodBackend(su.ctx), t, pos, vel, ref, R)
    # points near the water: see docs/models.md; and only paths the image method has (a point whose aspect lobe
    # faces away from a leg's source returns nothing on that path, in both backends alike)
    high = np.tile(pos[..., 2] > 0.3, (1, 4)) & (im.gain != 0)
    found = (pt.gain != 0) & high
    assert found.sum() >= 0.995 * high.sum()
    assert np.all(im.gain[found] != 0)
    db = 20 * np.log10(np.abs(pt.gain[found]) / np.abs(im.gain[found]))
    assert np.max(np.abs(db)) < 0.1
    ph = np.angle(pt.gain[found] / im.gain[found])
    assert np.max(np.abs(ph)) < 0.01
    assert np.max(np.abs(pt.length[found] - im.length[found])) < 1e-3
    # Doppler: float32 reflection vertices tilt the sea legs slightly (mHz)
    np.testing.assert_allclose(pt.doppler[found], im.doppler[found], atol=2e-2)
    # each of the four kinds is present
    for kind in range(4):
        assert np.any(found[:, pt.kind == kind])


def test_float32_delays_are_worse_than_float64_lengths(sea_setup):
    su, radar, scat, be = sea_setup
    t, pos, vel, ref, R = _poses(scat, 2, seed=3)
    im = su.paths(ImageMethodBackend(su.ctx), t, pos, vel, ref, R)
    be._length_mode = "float32"
    try:
        p32 = su.paths(be, t, pos, vel, ref, R)
    finally:
        be._length_mode = "float64"
    p64 = su.paths(be, t, pos, vel, ref, R)
    ok = (p32.gain != 0) & (im.gain != 0)
    k = 2 * math.pi / radar.wavelength
    e32 = np.max(np.abs(k * (p32.length[ok] - im.length[ok])))
    e64 = np.max(np.abs(k * (p64.length[ok] - im.length[ok])))
    assert e64 < 1e-3
    assert e32 > 10 * e64


def test_no_recompiles_across_poses(sea_setup):
    import drjit as dr

    su, radar, scat, be = sea_setup
    # a smooth motion (as in a run): roll, pitch and heave change every pulse. Heave is offset by 1 m so that no
    # point comes near the water: Sionna compiles a few kernels whenever its path count takes a new value
    # (docs/models.md), which a point gaining or losing its sea paths would cause.
    n = 12
    t = np.arange(n) / 500.0
    R = rotation_matrices(np.radians(3) * np.sin(t), np.radians(2) * np.cos(t), np.full(n, math.radians(45)))
    ref = np.stack([5000 + 1.8 * t, 1.8 * t, 1.0 + 0.1 * np.sin(3 * t)], 1)
    pos = ref[:, None, :] + np.einsum("tij,nj->tni", R, scat.positions)
    vel = np.zeros_like(pos)
    be.paths(PoseBlock(t[:2], pos[:2], vel[:2], ref[:2], np.zeros_like(ref[:2]), R[:2]))
    dr.set_flag(dr.JitFlag.KernelHistory, True)
    try:
        dr.kernel_history()
        be.paths(PoseBlock(t[2:], pos[2:], vel[2:], ref[2:], np.zeros_like(ref[2:]), R[2:]))
        hist = dr.kernel_history()
    finally:
        dr.set_flag(dr.JitFlag.KernelHistory, False)
    misses = [h for h in hist if h.get("type") == dr.KernelType.JIT and not h.get("cache_hit", True)]
    assert len(misses) == 0, [(h.get("size"), h.get("operation_count")) for h in misses]


def test_sea_off_matches_free_space():
    base = {"duration_s": 0.3, "seed": 2, "radar": {"noise": False},
            "processing": {"spectrogram_length": 32, "spectrogram_hop": 8, "spectrogram_nfft": 64},
            "outputs": {"figures": False, "range_doppler": False}, "sea": {"reflect": False}}
    fs = scenario.run(config.resolve(dict(base, backend="free_space")))
    rt = scenario.run(config.resolve(dict(base, backend="sionna")))
    a, b = fs.cases[0], rt.cases[0]
    # amplitudes: echo peak per pulse within 0.1 dB; spectrogram difference below -40 dB
    pa, pb = np.abs(a.echo).max(1), np.abs(b.echo).max(1)
    assert np.max(np.abs(20 * np.log10(pb / pa))) < 0.1
    sa, sb = a.spectrogram.power, b.spectrogram.power
    assert 10 * np.log10(np.sum((sa - sb) ** 2) / np.sum(sa**2)) < -40
    assert rt.info["backend"] == "sionna"


def test_scene_loads_in_plain_sionna_and_material_follows_frequency():
    from sionna.rt import load_scene

    from shipsim.sea.water import effective_conductivity, seawater_permittivity

    scene = load_scene(str(scene_path()), merge_shapes=False)
    assert {"sea", "ship"} <= set(scene.objects)
    mat = scene.objects["sea"].radio_material
    assert float(mat.relative_permittivity[0]) == pytest.approx(seawater_permittivity(3e9, 20, 35).real, rel=1e-5)
    assert float(mat.conductivity[0]) == pytest.approx(effective_conductivity(3e9, 20, 35), rel=1e-5)
    su = _Setup(config.validate({"backend": "sionna", "sea": {"reflect": True, "temperature_c": 10.0}}))
    su = _Setup(su.cfg, su.scat.subset(np.arange(4)))
    be = SionnaBackend(su.ctx)
    be._set_frequency(10e9)
    m = be._state.sea_material
    assert float(m.relative_permittivity[0]) == pytest.approx(seawater_permittivity(10e9, 10, 35).real, rel=1e-5)
    assert float(m.conductivity[0]) == pytest.approx(effective_conductivity(10e9, 10, 35), rel=1e-5)


def test_scene_and_solver_built_once_per_run(monkeypatch):
    import shipsim.backends.sionna as rb

    built = []
    orig = rb.SionnaBackend.__init__

    def counting(self, *a, **k):
        built.append(1)
        orig(self, *a, **k)
    monkeypatch.setattr(rb.SionnaBackend, "__init__", counting)
    cfg = config.resolve({"backend": "sionna", "duration_s": 0.1, "sea": {"reflect": False},
                          "processing": {"spectrogram_length": 16, "spectrogram_hop": 4, "spectrogram_nfft": 32},
                          "cases": [{"name": "a", "dofs": ["roll"]}, {"name": "b", "dofs": ["pitch"]}]})
    res = scenario.run(cfg)
    assert len(built) == 1  # one scene, one solver for both cases and all blocks
    assert res.info["backend_stats"]["solves"] >= 2


def test_aspect_dependent_rcs_same_in_sionna_and_image_method():
    from shipsim.ship.scatterers import ScattererSet

    cfg = config.validate({"backend": "sionna", "sea": {"reflect": True}, "sionna": {"retrace": "every"}})
    base = plan(cfg).scatterers.subset(np.arange(0, 100, 10))
    n = len(base)
    rng = np.random.default_rng(4)
    normals = rng.normal(size=(n, 3))
    scat = ScattererSet(base.positions, base.rcs, base.labels, "lobed", normals, np.full(n, 2.0))
    t, pos, vel, ref, R = _poses(scat, 2, seed=8, heave=1.0)
    su = _Setup(cfg, scat)
    pt = su.paths(SionnaBackend(su.ctx), t, pos, vel, ref, R)
    im = su.paths(ImageMethodBackend(su.ctx), t, pos, vel, ref, R)
    both = (pt.gain != 0) & (im.gain != 0)
    assert both.sum() > 10
    np.testing.assert_allclose(np.abs(pt.gain[both]), np.abs(im.gain[both]), rtol=0.012)  # 0.1 dB
    assert np.all((pt.gain == 0) <= (im.gain == 0) | (np.abs(im.gain) < 1e-3 * np.abs(im.gain).max()))


def test_analytic_sea_keeps_every_path_of_points_near_the_water():
    # the default sea_paths: analytic: every point above the water has its four paths, also the ones Sionna's
    # sampled search misses (each pose is lowered until its lowest point is 3 cm above the water)
    su = _Setup(config.validate({"backend": "sionna", "sea": {"reflect": True}, "sionna": {"retrace": "every"}}))
    be = SionnaBackend(su.ctx)
    assert be._state.sea_analytic and be._state.max_depth == 1  # a flat-sea scene: Sionna traces line of sight only
    t, pos, vel, ref, R = _poses(su.scat, 3, seed=5, heave=0.0)
    dz = 0.03 - pos[..., 2].min(axis=1)
    pos[..., 2] += dz[:, None]
    ref[:, 2] += dz
    pt = su.paths(be, t, pos, vel, ref, R)
    im = su.paths(ImageMethodBackend(su.ctx), t, pos, vel, ref, R)
    z = np.tile(pos[..., 2], (1, 4))
    assert np.any((z > 0) & (z < 0.1))
    np.testing.assert_array_equal(pt.gain != 0, im.gain != 0)
    n = len(su.scat)
    sea = slice(n, 4 * n)
    np.testing.assert_allclose(pt.gain[:, sea], im.gain[:, sea], rtol=1e-12, atol=0)
    np.testing.assert_allclose(pt.length, im.length, rtol=1e-12)
    on = pt.gain[:, :n] != 0  # direct paths: Sionna's
    assert np.max(np.abs(20 * np.log10(np.abs(pt.gain[:, :n][on] / im.gain[:, :n][on])))) < 0.1


def _wall_scene(folder, name, corners, material="metal"):
    from shipsim.rt.scenefile import write_scene

    return write_scene(folder, walls=[{"name": name, "corners": corners, "material": material}],
                       xml_name=f"{name}.xml")


@pytest.mark.parametrize("material", ["metal", "concrete"])
def test_wall_paths_found_with_image_theory_lengths_and_fresnel_gains(tmp_path, material):
    EPS0 = 8.8541878128e-12
    from shipsim.sea.water import fresnel_reflection

    # a vertical wall 80 m behind the ship, facing the radar (the plane x = X): radar-wall-point-radar,
    # radar-point-wall-radar and radar-wall-point-wall-radar exist for the points whose legs to the wall the hull
    # does not hide; the image method has no such paths
    X = 5080.0
    xml = _wall_scene(tmp_path, "wall", [[X, -150, -5], [X, 150, -5], [X, 150, 60], [X, -150, 60]], material)
    # the box test hull: its 100 isotropic points (the LCU's own points carry aspect lobes, whose zeros would
    # mix with the wall's visibility this test is about)
    cfg = config.validate({"backend": "sionna", "scene": str(xml), "sea": {"reflect": True},
                           "sionna": {"retrace": "every"}, "ship": {"hull": "box"}})
    base = plan(cfg).scatterers.subset(np.arange(0, 100, 5))
    su = _Setup(cfg, base)
    su.ctx = BackendContext(radar=su.radar, scatterers=su.scat, sea=su.plan.sea, scene=str(xml), options=cfg.sionna)
    be = SionnaBackend(su.ctx)
    assert be._state.extra == ["wall"] and be._state.max_depth == 3
    t, pos, vel, ref, R = _poses(su.scat, 3, seed=2, heave=0.5)
    pt = su.paths(be, t, pos, vel, ref, R)
    im = su.paths(ImageMethodBackend(su.ctx), t, pos, vel, ref, R)
    n = len(su.scat)
    assert im.num_paths == 4 * n and np.all(im.kind < 4)
    rp = np.asarray(su.radar.position, float)
    rw = rp.copy()
    rw[0] = 2 * X - rp[0]  # the radar mirrored in the wall plane
    d1 = np.linalg.norm(pos - rp, axis=2)
    dw = np.linalg.norm(pos - rw, axis=2)
    mat = be._state.scene.get("wall").radio_material
    omega = 2 * math.pi * su.radar.carrier
    eps = complex(float(mat.relative_permittivity[0]), -float(mat.conductivity[0]) / (EPS0 * omega))
    wall_id = next(o for o, nm in be._state.shape_name.items() if nm == "wall")
    seen = {1: set(), 2: set()}
    for c in np.nonzero(pt.kind == 4)[0]:
        _, i, s_in, s_out = be._columns[c]
        bounces = [s for s in (s_in, s_out) if s[0] >= 0]
        if any(s[0] != wall_id for s in bounces):
            continue  # a wall-and-sea path
        on = pt.gain[:, c] != 0
        nb = len(bounces)
        want = (dw if nb == 2 else d1)[:, i] + dw[:, i]
        np.testing.assert_allclose(pt.length[on, c], want[on], rtol=1e-9)  # the issue asks for 1e-6
        # gain: the direct path's times (d1/dw)^nb times the wall's Fresnel coefficient per bounce (TE: the
        # radar's vertical E field is perpendicular to the near-horizontal plane of incidence on a vertical wall)
        sin_psi = np.abs(pos[:, i, 0] - rw[0]) / dw[:, i]
        gam = fresnel_reflection(eps, np.arcsin(sin_psi), "H")
        ratio = pt.gain[on, c] / pt.gain[on, i] * (dw[on, i] / d1[on, i]) ** nb
        np.testing.assert_allclose(np.abs(ratio), np.abs(gam[on]) ** nb, rtol=0.02)  # 0.2 dB
        assert np.max(np.abs(np.angle(ratio / gam[on] ** nb))) < 0.05
        seen[nb].add(i)
    assert len(seen[1]) >= 4 and len(seen[2]) >= 4, seen
    # Doppler of a wall path: -(1/lambda) d/dt of its length, from the point's velocity along both legs
    assert np.all(np.isfinite(pt.doppler[pt.gain != 0]))


def test_wall_hides_the_sea_legs_it_crosses(tmp_path):
    # a low wall (top 4 m) 1 km in front of the ship: every line of sight passes above it, the sea legs of the
    # low points pass through it. Expected visibility from the segments' heights where they cross x = X.
    X, top = 4000.0, 4.0
    xml = _wall_scene(tmp_path, "breakwater", [[X, -300, -5], [X, 300, -5], [X, 300, top], [X, -300, top]])
    cfg = config.validate({"backend": "sionna", "scene": str(xml), "sea": {"reflect": True},
                           "sionna": {"retrace": "every"}, "ship": {"hull": "box"}})  # isotropic points
    su = _Setup(cfg, plan(cfg).scatterers.subset(np.arange(0, 100, 3)))
    su.ctx = BackendContext(radar=su.radar, scatterers=su.scat, sea=su.plan.sea, scene=str(xml), options=cfg.sionna)
    be = SionnaBackend(su.ctx)
    t, pos, vel, ref, R = _poses(su.scat, 2, seed=1, heave=0.5)
    pt = su.paths(be, t, pos, vel, ref, R)
    n = len(su.scat)
    rp = np.asarray(su.radar.position, float)

    def clear(a, b):  # segment a -> b [..., 3] does not cross the wall
        s = (X - a[..., 0]) / (b[..., 0] - a[..., 0])
        z = a[..., 2] + s * (b[..., 2] - a[..., 2])
        return ~((s > 0) & (s < 1) & (z < top))

    img = rp * np.array([1.0, 1.0, -1.0])
    f = pos[..., 2] / (pos[..., 2] + rp[2])
    S = pos + (img - pos) * f[..., None]
    vis_s = clear(np.broadcast_to(rp, S.shape), S) & clear(S, pos)
    vis_d = clear(pos, np.broadcast_to(rp, pos.shape))
    assert vis_d.all() and 0 < vis_s.sum() < vis_s.size  # the case is the one described
    np.testing.assert_array_equal(pt.gain[:, :n] != 0, vis_d)
    np.testing.assert_array_equal(pt.gain[:, n:2 * n] != 0, vis_s)
    np.testing.assert_array_equal(pt.gain[:, 3 * n:4 * n] != 0, vis_s)
