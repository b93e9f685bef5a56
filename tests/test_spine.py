"""The spine: one typed plan that every stage reads, layers that import one way, and the backend door for
installed plug-ins (issue 18)."""

from __future__ import annotations

import ast
import dataclasses
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from shipsim import config, resources, scenario
from shipsim.backends import registry
from shipsim.pipeline import build
from shipsim.pipeline.plan import Plan

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "shipsim"

#: the modules that may read a Scenario: the config itself, the build stage, and the sweep file's builder (which
#: derives the members' scenarios by Scenario.override and hands each to the build stage)
BUILDERS = ("shipsim.config", "shipsim.pipeline.build", "shipsim.sweep.spec")


# -- the plan ---------------------------------------------------------------------------------------------------------
def _scenario_models():
    """Every pydantic model class of a scenario except the backends' own options (which the plan carries as
    typed options)."""
    out, todo = set(), [config.Scenario]
    while todo:
        m = todo.pop()
        if m in out:
            continue
        out.add(m)
        for f in m.model_fields.values():
            for a in (f.annotation, *getattr(f.annotation, "__args__", ())):
                if isinstance(a, type) and issubclass(a, config.BaseModel):
                    todo.append(a)
    return out - {config.Sionna, config.Po}


def record_scenario_reads(monkeypatch):
    """Wrap the attribute access of every scenario model (:func:`_scenario_models`) for the rest of the test:
    returns the dict module -> {"Model.attribute"} of the reads from shipsim modules outside :data:`BUILDERS`
    (filled as they happen)."""
    readers = {}

    def wrap(cls):
        orig = cls.__getattribute__

        def getattribute(self, name):
            f = sys._getframe(1)
            mod = f.f_globals.get("__name__", "")
            if mod.startswith("shipsim") and mod not in BUILDERS and not name.startswith("__"):
                readers.setdefault(mod, set()).add(f"{type(self).__name__}.{name}")
            return orig(self, name)

        monkeypatch.setattr(cls, "__getattribute__", getattribute)

    for cls in _scenario_models():
        wrap(cls)
    return readers


@pytest.mark.filterwarnings("ignore")
def test_no_module_but_the_builders_reads_a_scenario(tmp_path, monkeypatch):
    """Every attribute read of a Scenario (or one of its sections) while shipsim runs a scenario end to end from
    the command line (plan, simulate, process, the result file, the figures, validate, the ship's particulars,
    and a sweep's shape checks) comes from config or the build stage (a sweep's run: tests/test_sweep.py).
    Recorded by wrapping the models' attribute access."""
    readers = record_scenario_reads(monkeypatch)
    from shipsim.cli import main

    import yaml

    user = yaml.safe_load(resources.scenario_path("paper_sea_state_4").read_text())
    user.update(duration_s=1.0, name="s")
    y = tmp_path / "s.yaml"
    y.write_text(yaml.safe_dump(user))
    assert main(["validate", str(y)]) == 0
    assert main(["run", str(y), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    assert main(["plot", str(tmp_path / "out" / "s.nc"), "--out", str(tmp_path / "plot")]) == 0
    assert main(["ship", str(y)]) == 0
    from shipsim.sweep import spec

    sw = spec.validate({"base": {"duration_s": 0.5, "outputs": {"figures": False}},
                        "grid": {"sea.heading_deg": [0, 90]}, "products": ["metrics", "spectrogram"]})
    assert sw is not None
    assert readers == {}, readers


def _check_frozen_and_typed(plan):
    """Every dataclass of shipsim reachable from ``plan`` (fields, tuples and mappings of them) is frozen with
    no untyped field (Any, object, a bare dict or list); its arrays are read-only and it holds no dict or list."""
    from collections.abc import Mapping

    todo, seen, checked = [(plan, "plan")], set(), set()
    while todo:
        obj, where = todo.pop()
        if id(obj) in seen:
            continue
        seen.add(id(obj))
        if isinstance(obj, np.ndarray):
            assert not obj.flags.writeable, where
            continue
        if isinstance(obj, (dict, list)):
            pytest.fail(f"{where}: a mutable {type(obj).__name__}")
        if isinstance(obj, Mapping):
            todo += [(v, f"{where}[{k!r}]") for k, v in obj.items()]
            continue
        if isinstance(obj, tuple):
            todo += [(v, f"{where}[{i}]") for i, v in enumerate(obj)]
            continue
        if not (dataclasses.is_dataclass(obj) and not isinstance(obj, type)
                and type(obj).__module__.startswith("shipsim")):
            continue
        checked.add(type(obj).__name__)
        assert type(obj).__dataclass_params__.frozen, (where, type(obj))
        for f in dataclasses.fields(obj):
            assert str(f.type) not in ("object", "Any", "dict", "list", "tuple") and f.type not in (object, dict, list), (
                where, f.name, f.type)
            assert "Any" not in str(f.type), (where, f.name, f.type)
            todo.append((getattr(obj, f.name), f"{where}.{f.name}"))
    # the walk reached the physics objects the plan carries, not only the plan's own classes
    assert {"Plan", "BackendContext", "ScattererSet", "Radar", "ShipTrack", "Estimates"} <= checked, checked
    return checked


def test_the_plan_is_typed_frozen_and_si():
    """Plan and its parts are frozen dataclasses with no untyped field; their arrays are read-only; angles and
    speeds are SI (rad, m/s) against the config's degrees and knots."""
    from shipsim.constants import KNOT

    cfg = config.load(resources.scenario_path("paper_sea_state_4")).override({"duration_s": 1.0})
    p = build.plan(cfg)
    assert isinstance(p, Plan)
    _check_frozen_and_typed(p)
    assert "ClutterCells" in _check_frozen_and_typed(build.plan(config.load(resources.scenario_path(
        "paper_sea_state_4_clutter")).override({"duration_s": 1.0})))  # with clutter cells
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.seed = 3
    assert p.motion.chi == pytest.approx(np.radians(cfg.sea.heading_deg), abs=0)
    assert p.motion.speed == pytest.approx(cfg.ship.speed_kn * KNOT, abs=0)
    assert p.course == pytest.approx(np.radians(cfg.course_deg), abs=0)
    # the stft axes are those of the spectrogram the run computes
    res = scenario.run(cfg)
    np.testing.assert_array_equal(res.cases[0].spectrogram.doppler, p.stft.doppler)
    np.testing.assert_array_equal(res.cases[0].spectrogram.t, p.stft.frames)
    # the resolved scenario travels as provenance
    assert res.resolved_config == cfg.to_dict()


def test_a_plan_run_twice_gives_the_same_result_twice():
    """The plan holds no random state: the run draws its streams from the plan's seed, so running one plan twice
    gives bit-identical echoes (and equals a run from the config)."""
    from shipsim.pipeline.run import execute

    cfg = config.load(resources.scenario_path("paper_sea_state_4")).override({"duration_s": 0.6})
    p = build.plan(cfg)
    a, b, c = execute(p), execute(p), scenario.run(cfg)
    for x in (b, c):
        for ca, cx in zip(a.cases, x.cases):
            assert np.array_equal(ca.echo, cx.echo) and np.array_equal(ca.motion, cx.motion)


def test_spectrogram_axes_equal_the_spectrogram_s_own():
    from shipsim.radar.processing import spectrogram, spectrogram_axes

    for n, length, hop, nfft, win in ((5000, 128, 8, 256, "hann"), (100, 128, 8, 256, "hann"), (3, 4, 1, 4, "hann"),
                                      (700, 64, 7, 64, "gaussian"), (200, 200, 3, 512, "hamming")):
        sg = spectrogram(np.ones(n, complex), 500.0, win, min(length, n), min(hop, length), nfft)
        f, t = spectrogram_axes(n, 500.0, win, min(length, n), min(hop, length), nfft)
        np.testing.assert_array_equal(f, sg.doppler)
        np.testing.assert_array_equal(t, sg.t)


# -- layers -------------------------------------------------------------------------------------------------------
def _imports():
    """module -> set of shipsim modules it imports (top level and inside functions), from the source."""
    mods = {}
    for path in PKG.rglob("*.py"):
        rel = path.relative_to(ROOT).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        name = ".".join(parts)
        pkg = name if path.name == "__init__.py" else name.rpartition(".")[0]
        out = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                out.update(a.name for a in node.names if a.name.startswith("shipsim"))
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = pkg.split(".")
                    base = base[: len(base) - node.level + 1]
                    target = ".".join(base + ([node.module] if node.module else []))
                else:
                    target = node.module or ""
                if target.startswith("shipsim"):
                    out.add(target)
                    out.update(f"{target}.{a.name}" for a in node.names)
        mods[name] = out
    known = set(mods)
    # a module's own packages are imported before it whatever it says (``from . import solve``): not an edge
    return {m: {t for t in ts if t in known and t != m and not m.startswith(t + ".")} for m, ts in mods.items()}


def test_no_import_circle_in_the_package():
    """No circle of imports anywhere in shipsim, counting the imports inside functions too (a circle there is
    a helper that lives in the wrong module, e.g. a sub-command reaching back into the command line)."""
    g = _imports()
    stages = set(g)
    seen, stack = {}, []

    def visit(m):
        seen[m] = 1
        stack.append(m)
        for n in sorted(g[m] & stages):
            if seen.get(n) == 1:
                pytest.fail("import circle: " + " -> ".join(stack[stack.index(n):] + [n]))
            if n not in seen:
                visit(n)
        stack.pop()
        seen[m] = 2

    for m in sorted(stages):
        if m not in seen:
            visit(m)


def test_layers_point_one_way():
    """rt (the Mitsuba/Dr.Jit runtime) sits below backends; the physics stages and the backends never import the
    pipeline, the command line, the figures or the sweep."""
    g = _imports()
    for m, ts in g.items():
        if m.startswith("shipsim.rt"):
            assert not any(t.startswith("shipsim.backends") for t in ts), (m, ts)
        if m.endswith(".__main__"):  # a command-line entry point of its own
            continue
        if m.split(".")[1:2] and m.split(".")[1] in ("sea", "motion", "ship", "radar", "clutter", "em", "rt",
                                                             "backends"):
            bad = {t for t in ts if t.count(".") >= 1 and t.split(".")[1] in ("pipeline", "cli", "plotting", "sweep",
                                                                          "scenario")}
            assert not bad, (m, bad)


# -- plug-in backends -------------------------------------------------------------------------------------------------
PLUGIN = '''
from pydantic import BaseModel, ConfigDict, Field
from shipsim.backends.base import Backend
from shipsim.backends.free_space import FreeSpaceBackend


class ScaledOptions(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    gain_db: float = Field(-6.0, le=0)


class ScaledBackend(Backend):
    """Free space scaled by a gain in dB."""

    name = "scaled_free_space"
    description = "free space scaled by backend_options.gain_db"
    options_model = ScaledOptions

    def __init__(self, context):
        super().__init__(context)
        self.inner = FreeSpaceBackend(context)
        self.factor = 10 ** (context.options.gain_db / 20)

    def paths(self, block):
        pt = self.inner.paths(block)
        pt.gain = self.factor * pt.gain
        return pt
'''


@pytest.fixture
def plugin(tmp_path, monkeypatch):
    """An installed package (a module and its dist-info with a shipsim.backends entry point) on sys.path."""
    site = tmp_path / "site"
    (site / "scaled_pkg").mkdir(parents=True)
    (site / "scaled_pkg" / "__init__.py").write_text(textwrap.dedent(PLUGIN))
    di = site / "scaled_pkg-0.1.dist-info"
    di.mkdir()
    (di / "METADATA").write_text("Metadata-Version: 2.1\nName: scaled-pkg\nVersion: 0.1\n")
    (di / "entry_points.txt").write_text("[shipsim.backends]\nscaled_free_space = scaled_pkg:ScaledBackend\n")
    monkeypatch.syspath_prepend(str(site))
    registry.refresh()
    yield site
    monkeypatch.undo()
    registry.refresh()
    sys.modules.pop("scaled_pkg", None)


SMALL = {"duration_s": 0.4, "radar": {"noise": False}, "outputs": {"figures": False},
         "motion": {"num_frequencies": 40}}


def test_an_installed_plug_in_backend_is_named_from_yaml_and_listed(plugin, tmp_path):
    """A package's shipsim.backends entry point: a scenario names it by backend: and gives its options in
    backend_options (validated by its own model, one-line errors); shipsim backends lists it."""
    a = scenario.run(config.validate(dict(SMALL)))
    b = scenario.run(config.validate(dict(SMALL, backend="scaled_free_space")))
    np.testing.assert_allclose(b.cases[0].echo, 10 ** (-6 / 20) * a.cases[0].echo, rtol=1e-12, atol=0)
    c = scenario.run(config.validate(dict(SMALL, backend="scaled_free_space", backend_options={"gain_db": -20})))
    np.testing.assert_allclose(c.cases[0].echo, 0.1 * a.cases[0].echo, rtol=1e-12, atol=0)
    with pytest.raises(config.ConfigError, match=r"^backend_options.gain_db: "):
        build.plan(config.validate(dict(SMALL, backend="scaled_free_space", backend_options={"gain_db": 3})))
    with pytest.raises(config.ConfigError, match=r"^backend_options: the free_space backend takes no options"):
        build.plan(config.validate(dict(SMALL, backend_options={"gain_db": 3})))
    assert "scaled_free_space" in registry.names()
    assert registry.origin("scaled_free_space") == "entry point scaled_pkg:ScaledBackend"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(plugin), os.environ.get("PYTHONPATH", "")]))
    r = subprocess.run([sys.executable, "-m", "shipsim", "backends"], capture_output=True, text=True, env=env,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    assert "scaled_free_space  entry point scaled_pkg:ScaledBackend, available" in r.stdout
    assert "free space scaled by backend_options.gain_db" in r.stdout
    y = tmp_path / "p.yaml"
    y.write_text("backend: scaled_free_space\nduration_s: 0.4\noutputs: {figures: false}\n")
    r = subprocess.run([sys.executable, "-m", "shipsim", "validate", str(y)], capture_output=True, text=True,
                       env=env, timeout=120)
    assert r.returncode == 0 and "backend scaled_free_space" in r.stdout, r.stderr


def test_a_broken_plug_in_is_one_line(tmp_path, monkeypatch):
    site = tmp_path / "site"
    di = site / "broken_pkg-0.1.dist-info"
    di.mkdir(parents=True)
    (di / "METADATA").write_text("Metadata-Version: 2.1\nName: broken-pkg\nVersion: 0.1\n")
    (di / "entry_points.txt").write_text("[shipsim.backends]\nbroken = broken_pkg_missing:Nothing\n")
    monkeypatch.syspath_prepend(str(site))
    registry.refresh()
    try:
        with pytest.raises(config.ConfigError, match=r"^backend: backend 'broken': its entry point "
                                                     r"broken_pkg_missing:Nothing does not load \(ModuleNotFound"):
            build.plan(config.validate(dict(SMALL, backend="broken")))
        rows = {r["name"]: r for r in registry.describe()}
        assert not rows["broken"]["available"] and "does not load" in rows["broken"]["why"]
    finally:
        monkeypatch.undo()
        registry.refresh()


def test_a_backend_s_modules_are_found_without_importing_them(tmp_path, monkeypatch):
    """Backend.available() looks for ``requires`` (dotted names) on the import path without running any of
    their packages (find_spec of "sionna.rt" imports sionna: about 2 s for ``shipsim backends``)."""
    from shipsim.backends.base import Backend, module_found

    pkg = tmp_path / "heavy_pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("raise RuntimeError('heavy_pkg was imported')\n")
    (pkg / "sub" / "__init__.py").write_text("raise RuntimeError('heavy_pkg.sub was imported')\n")
    (pkg / "sub" / "leaf.py").write_text("")
    monkeypatch.syspath_prepend(str(tmp_path))
    assert module_found("heavy_pkg") and module_found("heavy_pkg.sub") and module_found("heavy_pkg.sub.leaf")
    assert not module_found("heavy_pkg.missing") and not module_found("heavy_pkg.sub.leaf.deeper")
    assert not module_found("no_such_package_here.sub")
    assert "heavy_pkg" not in sys.modules and "heavy_pkg.sub" not in sys.modules

    class Needs(Backend):
        name = "needs_heavy"
        requires = ("heavy_pkg.sub.leaf", "heavy_pkg.other")

    ok, why = Needs.available()
    assert not ok and why == "needs the module 'heavy_pkg.other'"
    assert "heavy_pkg" not in sys.modules
