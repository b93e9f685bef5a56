"""The stages and seams: typed config, validate == run's checks, the backend registry and protocol, the shared
rules, one analytic case through every backend, the retrace scheduler without Sionna, progress, package data."""

import math
import threading
from pathlib import Path

import numpy as np
import pytest

from helpers import quick_config
from shipsim import config, scenario
from shipsim.backends import registry
from shipsim.backends.base import Backend, BackendContext, PoseBlock, SeaSurface, apply_rules
from shipsim.backends.retrace import RetracePolicy, trace_plan, visibility_classes
from shipsim.cli import main
from shipsim.errors import ConfigError

ROOT = Path(__file__).resolve().parents[1]
SMALL = {"duration_s": 0.4, "motion": {"num_frequencies": 30}, "radar": {"noise": False},
         "processing": {"spectrogram_length": 32, "spectrogram_hop": 8, "spectrogram_nfft": 64},
         "outputs": {"figures": False}}


def _write(tmp_path, text, name="s.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return p


@pytest.mark.parametrize("text,msg", [
    ("geometry: {range_m: 500}\n", "geometry.range_m: the ship (reaching 21 m from its reference point) comes "
                                   "within the radar's blind range 1499 m"),
    ("motion: {num_frequencies: 20000}\nsea: {spreading: cos2s, num_directions: 181}\n",
     "motion.num_frequencies: 3620000 wave components"),
    ("processing: {spectrogram_hop: 1, spectrogram_length: 64, spectrogram_nfft: 1048576}\nduration_s: 60\n",
     "processing.spectrogram_hop: the spectrograms have"),
    ("name: ../../escaped\n", "name: must be a plain file name"),
    ("name: /abs/dir/x\n", "name: must be a plain file name"),
    ("radar: {carrier_hz: 40.0e6}\n", "radar.carrier_hz: must be above half the LFM bandwidth"),
    ("seed: 18446744073709551616\n", "seed: must be in [0, 9223372036854775807]"),
    ("duration_s: 1.0e308\n", "pulses, above the limit 5000000 (duration_s * prf_hz)"),
    ("ship: {hull_mesh: nope.ply}\n", "nope.ply: file not found"),
    ("duration_s: 1\nduration_s: 2\n", "duplicate key 'duration_s' (first on line 1)"),
])
def test_validate_refuses_what_run_refuses(tmp_path, capsys, text, msg):
    p = _write(tmp_path, text)
    assert main(["validate", str(p)]) == 2
    err = capsys.readouterr().err
    assert msg in err and err.count("\n") == 1 and "Traceback" not in err
    assert main(["run", str(p), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    assert msg in capsys.readouterr().err
    assert not (tmp_path / "o").exists()  # refused before any output


def test_long_record_is_planned_streamed_and_refused_in_memory(tmp_path, capsys):
    """1 h at 1000 Hz: 'shipsim run' streams the echoes (a block held at a time) behind a range gate on the track,
    so it is accepted; the in-memory API refuses it up front with the numbers."""
    from shipsim.pipeline.build import plan

    p = _write(tmp_path, "duration_s: 3600\nradar: {prf_hz: 1000}\n")
    assert main(["validate", str(p)]) == 0
    assert "3600000 pulses x" in capsys.readouterr().out
    cfg = config.load(p)
    pl = plan(cfg, to_file=True)
    nb = pl.window.num_bins
    assert pl.window.moving and nb < 100
    assert pl.estimates["echo_bytes"] == 1000 * nb * 16  # one block of echoes held, whatever the record length
    with pytest.raises(ConfigError, match=r"duration_s: the run needs about .* GiB .* above the limit 6 GiB"):
        scenario.run(cfg)


def test_range_gate_follows_the_track():
    """A ship sailing away at 30 kn for 30 s: the gate moves in whole bins every block so the ship stays inside;
    with range_gate: fixed one window covers the whole 463 m track. The ship's echo peak sits at its range."""
    from shipsim.constants import C0

    # the box test hull: this test is about the gate, not the ship (its isotropic points fill the window)
    base = dict(SMALL, duration_s=30.0, ship={"speed_kn": 30.0, "hull": "box"}, geometry={"course_deg": 0.0},
                motion={"num_frequencies": 10, "dofs": []})
    track = scenario.run(quick_config(base, radar={"noise": False, "prf_hz": 500.0}))
    fixed = scenario.run(quick_config(base, radar={"noise": False, "prf_hz": 500.0, "range_gate": "fixed"}))
    assert track.info["num_range_bins"] < fixed.info["num_range_bins"] / 3
    off = track.info["range_gate_offset"]
    assert off[0] == 0 and off[-1] > 400 and np.all(np.diff(off) >= 0)
    # the strongest bin of each pulse is within 25 m (the hull) of the ship's reference range
    c = track.cases[0]
    r_peak = track.ranges[np.argmax(np.abs(c.echo), axis=1)] + off
    r_ship = np.hypot(5000 + 30 * 0.514444 * track.t, 20.0)
    assert np.max(np.abs(r_peak - r_ship)) < 25.0
    # both windows give the same slow-time signal (coherent sum over the bins); at the very end of the track the
    # fixed window's far edge (no room for the response's -70 dB tails) cuts 1e-4 of it, so those pulses are left out
    np.testing.assert_allclose(np.abs(c.echo.sum(1))[:-100], np.abs(fixed.cases[0].echo.sum(1))[:-100], rtol=1e-6)
    assert C0 > 0


def test_streamed_file_equals_in_memory_dataset(tmp_path):
    """ResultWriter (block by block, as 'shipsim run') writes the same variables and values as to_dataset."""
    from shipsim import io

    cfg = quick_config(SMALL, duration_s=2.5, radar={"noise": True},
                       cases=[{"name": "all", "dofs": ["heave", "roll", "pitch", "yaw"]}, {"name": "roll",
                                                                                         "dofs": ["roll"]}])
    mem = io.to_dataset(scenario.run(cfg))
    with io.ResultWriter(tmp_path / "s.nc") as w:
        res = scenario.run(cfg, sink=w)
    assert res.cases[0].echo is None and res.cases[0].doppler is None
    ds = io.read_result(tmp_path / "s.nc")
    assert set(ds.variables) == set(mem.variables)
    for name in mem.variables:
        np.testing.assert_array_equal(ds[name].values, mem[name].values, err_msg=name)
        assert ds[name].attrs.get("units") == mem[name].attrs.get("units"), name
    assert set(ds.coords) == set(mem.coords)
    assert ds.attrs["resolved_config_json"] == mem.attrs["resolved_config_json"]
    assert not list(tmp_path.glob(".*.tmp"))
    # the light reader of the figures gives the same values as xarray
    with io.ResultView(tmp_path / "s.nc") as v:
        for name in ("echo_re", "spectrogram", "case", "case_dofs", "scatterer_label", "range_gate_offset"):
            np.testing.assert_array_equal(v[name].values, ds[name].values, err_msg=name)
        np.testing.assert_array_equal(v["doppler_analytic"][1, ::7].values, ds["doppler_analytic"].values[1, ::7])
        assert v.sizes["slow_time"] == ds.sizes["slow_time"] and {"case_dofs", "range"} <= v.coords


def test_doppler_stats_equal_one_pass_metrics():
    from shipsim.radar.processing import DopplerStats, doppler_metrics

    rng = np.random.default_rng(1)
    f = rng.normal(3.0, 20.0, (2500, 7))
    f[rng.random(f.shape) < 0.1] = np.nan
    w = rng.random(7)
    acc = DopplerStats()
    for s in range(0, 2500, 1000):
        acc.update(f[s:s + 1000], w)
    one, blk = doppler_metrics(f, w), acc.result()
    for k in one:
        assert blk[k] == pytest.approx(one[k], rel=1e-12), k


def test_override_revalidates_and_config_is_immutable():
    cfg = quick_config(SMALL)
    c2 = cfg.override({"sea.heading_deg": 90, "seed": 3})
    assert (c2.sea.heading_deg, c2.seed, cfg.sea.heading_deg, cfg.seed) == (90, 3, 45.0, 0)
    with pytest.raises(ConfigError, match=r"^radar.prf_hz: must be > 0, got -1$"):
        cfg.override({"radar.prf_hz": -1})
    with pytest.raises(Exception):
        cfg.seed = 5  # frozen
    # hs_m given: sea_state is cleared, and an override keeps the user's choice
    c3 = config.validate({"sea": {"hs_m": 2.0}})
    assert c3.sea.sea_state is None and c3.override(seed=1).sea.hs_m == 2.0


def test_deprecated_aspect_key_is_the_course(monkeypatch):
    import warnings

    monkeypatch.setattr(config, "_warned", set())  # as in a fresh process
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        a = config.validate({"geometry": {"aspect_deg": 30}})
        config.validate({"geometry": {"aspect_deg": 20}})  # once per process
    texts = [str(w.message) for w in caught if issubclass(w.category, config.DeprecatedKeyWarning)]
    assert texts == ["geometry.aspect_deg is deprecated: use geometry.course_deg (same value and meaning)"]
    b = config.validate({"geometry": {"course_deg": 30}})
    assert a.course_deg == b.course_deg == a.geometry.course_deg == 30 and a.geometry.aspect_deg is None
    assert a.to_dict() == b.to_dict()
    with pytest.raises(ConfigError, match=r"^geometry: give geometry.course_deg \(aspect_deg is its deprecated "
                                          r"name\), not both$"):
        config.validate({"geometry": {"aspect_deg": 30, "course_deg": 30}})
    with pytest.raises(ConfigError, match=r"^geometry.aspect_deg: must be in \[-360, 360\], got 400$"):
        config.validate({"geometry": {"aspect_deg": 400}})
    # an override under either name replaces the other
    assert a.override({"geometry.course_deg": 10}).course_deg == 10
    assert a.override({"geometry": {"course_deg": 11}}).course_deg == 11
    assert b.override({"geometry.aspect_deg": 12}).course_deg == 12
    with pytest.raises(ConfigError, match="not both"):
        a.override({"geometry": {"aspect_deg": 1, "course_deg": 2}})


def test_packaged_configs_use_the_current_key_names():
    """No packaged example uses a deprecated key (so overriding the new name works on each), and the copies in
    shipsim/data/configs are the repository's configs/."""
    import warnings

    from shipsim.resources import example_path

    for p in sorted((ROOT / "configs").glob("*.yaml")):
        assert (ROOT / "shipsim" / "data" / "configs" / p.name).read_bytes() == p.read_bytes(), p.name
        if p.name.startswith("sweep_"):
            continue
        text = p.read_text()
        for old in config.DEPRECATED_KEYS:
            assert f" {old.split('.')[-1]}:" not in text, (p.name, old)
        with warnings.catch_warnings():
            warnings.simplefilter("error", config.DeprecatedKeyWarning)
            cfg = config.load(example_path(p.stem))
        assert cfg.override({"geometry.course_deg": 30.0}).course_deg == 30.0


def test_backend_options_is_an_open_mapping():
    assert config.validate({}).backend_options == {}
    assert config.validate({"backend_options": None}).backend_options == {}
    opts = {"gain_db": -6, "mode": {"nested": [1, 2]}}
    assert config.validate({"backend_options": opts}).backend_options == opts
    with pytest.raises(ConfigError, match=r"^backend_options: must be a mapping of option names to values, got 5$"):
        config.validate({"backend_options": 5})
    with pytest.raises(ConfigError, match=r"^backend_options: an option name must be a string, got 3$"):
        config.validate({"backend_options": {3: 1}})


def test_configuration_reference_is_up_to_date():
    assert (ROOT / "docs" / "configuration.md").read_text() == config.reference_markdown(), \
        "docs/configuration.md is stale: regenerate with 'shipsim config --reference > docs/configuration.md'"


def test_config_defaults_round_trip(capsys):
    import yaml

    assert main(["config", "--defaults"]) == 0
    d = yaml.safe_load(capsys.readouterr().out)
    assert config.validate(d).to_dict() == config.validate({}).to_dict()


# -- one analytic case through every backend -----------------------------------------------------------------
def _one_point_block(z=3.0, R=5000.0, h=20.0):
    pos = np.array([[[R, 0.0, z]]])
    return PoseBlock(np.zeros(1), pos, np.zeros_like(pos), pos[:, 0], np.zeros((1, 3)), np.eye(3)[None])


def _context(backend, reflect):
    from shipsim.pipeline.build import build_radar
    from shipsim.ship.scatterers import ScattererSet

    cfg = config.validate({"backend": backend, "sea": {"reflect": reflect}})
    radar = build_radar(cfg.radar)
    scat = ScattererSet(np.array([[0.0, 0.0, 3.0]]), np.array([1.0]))
    from shipsim.pipeline.build import build_sea_surface

    return BackendContext(radar=radar, scatterers=scat, sea=build_sea_surface(cfg.sea, radar.carrier), options=cfg.sionna), radar


def _available(name):
    if name != "sionna":
        return True
    try:
        from shipsim.rt.llvm import init_mitsuba

        init_mitsuba()
        import sionna.rt  # noqa: F401
        return True
    except Exception:  # noqa: BLE001
        return False


@pytest.mark.parametrize("name", registry.names())
@pytest.mark.parametrize("reflect", [False, True])
def test_point_above_flat_sea_every_backend(name, reflect):
    """A unit-RCS point 3 m above a flat sea at 5 km: the direct path is the radar equation
    lambda sqrt(sigma) / ((4 pi)^1.5 R^2) at length 2R; with a reflecting sea, backends that model multipath add
    the image paths of lengths d1 + d2 and 2 d2 (d2 to the radar's image) with Fresnel gains."""
    if not _available(name):
        pytest.skip("Sionna RT not installed")
    if name == "po":
        pytest.skip("a mesh backend has no point paths (its closed forms: tests/test_po.py)")
    from shipsim.sea.water import fresnel_reflection

    ctx, radar = _context(name, reflect)
    be = registry.get(name)(ctx)
    assert isinstance(be, Backend)
    blk = _one_point_block()
    pt = apply_rules(be.paths(blk), blk, ctx.scatterers, radar.position)
    lam = radar.wavelength
    d1 = math.dist((5000, 0, 3), (0, 0, 20))
    d2 = math.dist((5000, 0, 3), (0, 0, -20))
    k = lam / (4 * math.pi) ** 1.5
    direct = pt.kind == 0
    assert np.count_nonzero(direct) == 1
    assert pt.length[0, direct][0] == pytest.approx(2 * d1, abs=1e-9)
    assert abs(pt.gain[0, direct][0]) == pytest.approx(k / d1**2, rel=1e-4)
    multipath = reflect and name != "free_space"
    assert np.count_nonzero(pt.gain[0, ~direct]) == (3 if multipath else 0)
    if multipath:
        gam = complex(fresnel_reflection(ctx.sea.permittivity, math.asin(23 / d2), "V"))
        want = {1: (d1 + d2, k * gam / (d1 * d2)), 2: (d1 + d2, k * gam / (d1 * d2)), 3: (2 * d2, k * gam**2 / d2**2)}
        for kind, (length, g) in want.items():
            col = pt.kind == kind
            assert pt.length[0, col][0] == pytest.approx(length, abs=1e-3)
            assert abs(pt.gain[0, col][0]) == pytest.approx(abs(g), rel=0.012)
    # the shared rule: below the sea, nothing
    low = _one_point_block(z=-0.5)
    q = apply_rules(be.paths(low), low, ctx.scatterers, radar.position)
    assert np.all(q.gain == 0) and np.all(np.isnan(q.doppler))


@pytest.mark.parametrize("name", registry.names())
def test_end_to_end_through_the_orchestrator(name):
    if not _available(name):
        pytest.skip("Sionna RT not installed")
    ticks = []
    res = scenario.run(quick_config(SMALL, backend=name, duration_s=0.2, sea={"reflect": True}),
                       progress=lambda done, total, msg="": ticks.append((done, total)))
    c = res.cases[0]
    assert c.echo.shape == (100, res.info["num_range_bins"]) and np.all(np.isfinite(c.echo))
    assert np.abs(c.echo).max() > 0
    assert ticks[-1] == (100, 100) and res.info["backend"] == name


# -- adding a backend (docs/architecture.md) -----------------------------------------------------------------
class HalfGainBackend(Backend):
    """Free space at half the amplitude (-6 dB): the docs/architecture.md example."""

    name = "half_gain"
    description = "free space at half the amplitude (-6 dB)"

    def __init__(self, context):
        from shipsim.backends.free_space import FreeSpaceBackend

        super().__init__(context)
        self.inner = FreeSpaceBackend(context)

    def paths(self, block):
        pt = self.inner.paths(block)
        pt.gain = 0.5 * pt.gain
        return pt


def test_adding_a_backend_is_one_class_and_one_registration():
    registry.register("half_gain", HalfGainBackend)
    try:
        a = scenario.run(quick_config(SMALL, backend="free_space"))
        b = scenario.run(quick_config(SMALL, backend="half_gain"))
        np.testing.assert_allclose(b.cases[0].echo, 0.5 * a.cases[0].echo, rtol=1e-12, atol=0)
        with pytest.raises(ValueError, match="already registered"):
            registry.register("half_gain", HalfGainBackend)
    finally:
        registry.unregister("half_gain")
    with pytest.raises(ConfigError, match=r"backend: must be one of \['free_space', 'image_method', 'sionna', 'po'\]"):
        quick_config(SMALL, backend="half_gain")


def test_registration_validates_the_backend_class():
    """A class that is not a Backend, whose name disagrees, without paths(), with a non-pydantic options model or
    a bad requires is refused at registration, naming what is wrong."""

    class NoPaths(Backend):
        name = "no_paths"

    class WrongName(HalfGainBackend):
        name = "other"

    class BadOptions(HalfGainBackend):
        name = "bad_options"
        options_model = dict

    class BadRequires(HalfGainBackend):
        name = "bad_requires"
        requires = "numpy"

    class Plain:
        name = "plain"

        def paths(self, block):
            return None

    for name, cls, msg in (("plain", Plain, "must be a subclass of shipsim.backends.base.Backend"),
                           ("no_paths", NoPaths, "does not define paths"),
                           ("half_gain", WrongName, "has name 'other'"),
                           ("bad_options", BadOptions, "options_model must be a pydantic model"),
                           ("bad_requires", BadRequires, "requires must be a tuple"),
                           ("Bad-Name", HalfGainBackend, "a backend name is lower case")):
        with pytest.raises(ValueError, match=msg):
            registry.register(name, cls)
        assert name not in registry.names(plugins=False)
    with pytest.raises(ValueError, match="already registered"):
        registry.register("free_space", HalfGainBackend)


def test_every_builtin_backend_declares_its_hooks():
    """Each built-in is a validated Backend with a one-line description, its options model (a scenario section
    of its name, or none) and the modules it requires; shipsim's own hooks have no-op defaults."""
    from shipsim import config

    for name in ("free_space", "image_method", "sionna", "po"):
        cls = registry.get(name)
        assert issubclass(cls, Backend) and cls.name == name and cls.description
        if cls.options_model is not None:
            assert config.Scenario.model_fields[name].annotation is cls.options_model
    assert registry.get("free_space").check(None) is None
    assert registry.get("sionna").progress_within_blocks and not registry.get("free_space").progress_within_blocks
    rows = {r["name"]: r for r in registry.describe()}
    assert rows["free_space"]["available"] and rows["free_space"]["origin"] == "built-in"


class _ReportingBackend(Backend):
    """Free space that reports progress within each block, as the ray tracer does."""

    name = "reporting"
    progress_within_blocks = True

    def __init__(self, context):
        from shipsim.backends.free_space import FreeSpaceBackend

        super().__init__(context)
        self.inner, self.report = FreeSpaceBackend(context), None

    def set_progress(self, callback):
        self.report = callback

    def paths(self, block):
        n = len(block.t)
        for k in (n // 2, n):
            if self.report is not None:
                self.report(k)
        return self.inner.paths(block)


class _FailingBackend(Backend):
    """Free space whose first block has a non-finite gain and whose second block raises."""

    name = "failing"

    def __init__(self, context):
        from shipsim.backends.free_space import FreeSpaceBackend

        super().__init__(context)
        self.inner, self.calls = FreeSpaceBackend(context), 0

    def paths(self, block):
        self.calls += 1
        if self.calls == 2:
            raise RuntimeError("the second block fails")
        pt = self.inner.paths(block)
        pt.gain = np.where(np.arange(pt.gain.shape[1]) == 0, np.nan, pt.gain)
        return pt


LONGER = dict(SMALL, duration_s=6.0)  # 3 blocks of 1000 pulses


def test_progress_within_blocks_never_goes_back():
    """A backend that reports within its blocks: the pulses done only grow."""
    registry.register("reporting", _ReportingBackend)
    try:
        seen = []
        scenario.run(quick_config(LONGER, backend="reporting"), progress=lambda d, t, m="": seen.append(d))
    finally:
        registry.unregister("reporting")
    assert seen == sorted(seen) and seen[-1] == 3000 and len(set(seen)) > 4


def test_a_block_s_own_error_is_reported_before_the_next_block_s():
    """Block k's error (a non-finite echo) comes before an error of block k + 1."""
    registry.register("failing", _FailingBackend)
    try:
        with pytest.raises(ConfigError, match="is not finite at pulse 0"):
            scenario.run(quick_config(LONGER, backend="failing"))
    finally:
        registry.unregister("failing")


# -- the retrace scheduler, without a ray tracer -------------------------------------------------------------
def _rot(angles):
    from shipsim.ship.kinematics import rotation_matrices

    return rotation_matrices(np.asarray(angles), np.zeros(len(angles)), np.zeros(len(angles)))


def test_trace_plan_modes():
    n = 50
    ref = np.zeros((n, 3))
    R = _rot(np.zeros(n))
    assert trace_plan(RetracePolicy("every"), ref, R).all()
    fixed = trace_plan(RetracePolicy("fixed", every=10), ref, R)
    assert list(np.nonzero(fixed)[0]) == [0, 10, 20, 30, 40, 49]
    # adaptive: a still ship is traced at the ends and every max_interval pulses
    still = trace_plan(RetracePolicy("adaptive", max_interval=20), ref, R)
    assert list(np.nonzero(still)[0]) == [0, 20, 40, 49]
    # a steady roll of 0.3 deg per pulse against a 1 deg threshold: every 4th pulse (1.2 deg > 1 deg)
    roll = trace_plan(RetracePolicy("adaptive", angle=math.radians(1.0)), ref, _rot(np.radians(0.3) * np.arange(n)))
    assert list(np.nonzero(roll)[0])[:4] == [0, 4, 8, 12]
    # a translation of 0.5 m per pulse against 2 m: every 5th pulse
    ref2 = np.zeros((n, 3))
    ref2[:, 0] = 0.5 * np.arange(n)
    tr = trace_plan(RetracePolicy("adaptive", translation=2.0), ref2, R)
    assert list(np.nonzero(tr)[0])[:3] == [0, 5, 10]


def test_visibility_class_change_triggers_a_trace():
    n = 10
    ref = np.tile([5000.0, 0, 0], (n, 1))
    R = _rot(np.zeros(n))
    z = np.where(np.arange(n) < 6, 1.0, -1.0)  # the point dips under water at pulse 6
    pos = ref[:, None, :] + np.stack([np.full(n, 30.0), np.zeros(n), z], 1)[:, None, :]
    cls = visibility_classes(pos, ref, R, (0, 0, 20.0), np.zeros(3), np.array([20.0, 5.0, 3.0]), 0.5)
    assert list(cls[:, 0]) == [2] * 6 + [0] * 4
    plan = trace_plan(RetracePolicy("adaptive"), ref, R, cls)
    assert list(np.nonzero(plan)[0]) == [0, 6, 9]


# -- no shared state ------------------------------------------------------------------------------------------
def test_two_runs_in_threads_equal_serial():
    cfg = quick_config(SMALL, cases=[{"name": "a", "dofs": ["roll"]}, {"name": "b", "dofs": ["pitch", "heave"]}])
    ref = scenario.run(cfg)
    out = [None, None]

    def go(i):
        out[i] = scenario.run(cfg)
    th = [threading.Thread(target=go, args=(i,)) for i in range(2)]
    [t.start() for t in th]
    [t.join() for t in th]
    for r in out:
        for c, c0 in zip(r.cases, ref.cases):
            np.testing.assert_array_equal(c.echo, c0.echo)


# -- package data ---------------------------------------------------------------------------------------------
def test_packaged_data_equals_the_repository_copies():
    from shipsim.resources import data_dir

    for sub in ("scenes", "configs"):
        top = sorted(p.relative_to(ROOT / sub) for p in (ROOT / sub).rglob("*") if p.is_file())
        pkg = sorted(p.relative_to(data_dir() / sub) for p in (data_dir() / sub).rglob("*") if p.is_file())
        assert top == pkg, sub
        for rel in top:
            assert (ROOT / sub / rel).read_bytes() == (data_dir() / sub / rel).read_bytes(), f"{sub}/{rel}"


def test_example_names_and_scene_key(tmp_path):
    from shipsim.resources import example_path, scene_path

    assert config.load(example_path("default")).name == "default"
    with pytest.raises(ConfigError, match="no such example scenario"):
        example_path("nope")
    p = _write(tmp_path, "scene: my_scene.xml\n", "userscene.yaml")
    cfg = config.load(p)
    assert cfg.scene == str(tmp_path / "my_scene.xml") and cfg.name == "userscene"
    assert main(["validate", str(p)]) == 2  # the scene file does not exist
    assert scene_path().is_file()
