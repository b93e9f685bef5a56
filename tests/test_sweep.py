"""shipsim sweep (issue 12): seeds, stores bit-identical for 1 and 2 workers, a scheduler address and a run resumed
after a kill; failures recorded; the sweep file's errors; limits; the report, the export and the roll-variance check.
Tiny scenarios (0.5 s, 20 wave components) keep every sweep to a few seconds."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("dask.distributed")
pytest.importorskip("zarr")

from shipsim.cli import main  # noqa: E402
from shipsim.errors import ConfigError, ShipsimError  # noqa: E402
from shipsim.sweep import engine, spec, store  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]

TINY = """\
name: tiny
base:
  duration_s: 0.5
  seed: 1
  motion: {num_frequencies: 20}
  processing: {spectrogram_length: 64, spectrogram_hop: 16, spectrogram_nfft: 64}
  cases:
    - {name: all}
    - {name: pitch, dofs: [pitch]}
    - {name: roll, dofs: [roll]}
grid:
  sea.sea_state: [3, 5]
zip:
  track: {sea.heading_deg: [60, 90], ship.speed_kn: [3, 6]}
seeds: 4
seed: 11
products: [metrics, spectrogram]
spectrogram_cases: [all]
executor: serial
"""


def _write(tmp_path, text, name="tiny.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def assert_same_store(a, b):
    """Every variable and attribute equal, bit for bit (except the members' run times, VOLATILE)."""
    da, db = store.open_dataset(a), store.open_dataset(b)
    assert set(da.variables) == set(db.variables)
    for name in da.variables:
        if name in store.VOLATILE:
            continue
        x, y = np.asarray(da[name].values), np.asarray(db[name].values)
        assert x.dtype == y.dtype, name
        if x.dtype.kind == "f":
            assert np.array_equal(x, y, equal_nan=True), name
            assert np.array_equal(x.view(np.uint8), y.view(np.uint8)), name  # bit-identical, NaNs too
        else:
            assert np.array_equal(x, y), name
    assert da.attrs == db.attrs
    assert bool(da["done"].all()) and bool(db["done"].all())


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The tiny sweep run serially: the store every other executor must reproduce."""
    d = tmp_path_factory.mktemp("sweep_ref")
    f = _write(d, TINY)
    path = d / "ref.zarr"
    summ = engine.run_sweep(spec.load(f), path, log=lambda s: None)
    assert summ["done"] == 16 and not summ["failed"]
    return f, path


# -- seeds and members --------------------------------------------------------------------------------------
def test_member_seeds_are_the_spawned_children(tmp_path):
    sw = spec.load(_write(tmp_path, TINY))
    kids = np.random.SeedSequence(11).spawn(sw.num_members)
    want = [int(k.generate_state(1, np.uint64)[0]) >> 1 for k in kids]
    assert sw.member_seeds().tolist() == want
    assert len(set(want)) == sw.num_members
    # child i is SeedSequence(seed, spawn_key=(i,)): a member's seed depends on its index only
    assert int(np.random.SeedSequence(11, spawn_key=(5,)).generate_state(1, np.uint64)[0]) >> 1 == want[5]
    assert sw.shape == (2, 2, 4) and sw.dims == ("sea_state", "track", "seed")
    assert sw.member_overrides(sw.num_members - 1) == {"sea.sea_state": 5, "sea.heading_deg": 90,
                                                       "ship.speed_kn": 6, "seed": want[-1]}
    assert sw.member_config(3).seed == want[3] and sw.member_config(3).sea.heading_deg == 60


def test_store_layout(reference):
    _, path = reference
    ds = store.open_dataset(path)
    assert ds["metrics"].dims == ("sea_state", "track", "seed", "case", "metric")
    assert ds["spectrogram"].dims == ("sea_state", "track", "seed", "spectrogram_case", "doppler", "frame")
    assert ds["spectrogram"].dtype == np.float32 and ds.sizes["doppler"] == 64
    assert list(ds["heading_deg"].values) == [60, 90] and ds["heading_deg"].attrs["config_key"] == "sea.heading_deg"
    assert [str(c) for c in ds["case"].values] == ["all", "pitch", "roll"]
    cfg = json.loads(str(ds["config_json"].values[1, 0, 2]))
    assert cfg["sea"]["sea_state"] == 5 and cfg["sea"]["heading_deg"] == 60 and cfg["ship"]["speed_kn"] == 3
    assert cfg["seed"] == int(ds["member_seed"].values[1, 0, 2])
    assert json.loads(str(ds["software"].values[0, 0, 0]))["shipsim"]
    assert (np.asarray(ds["error"].values) == "").all()
    # one chunk per member: workers never write the same chunk
    assert ds["metrics"].encoding["chunks"][:3] == (1, 1, 1)


# -- executors: bit-identical stores ------------------------------------------------------------------------
def test_local_cluster_two_workers_gives_the_serial_store(reference, tmp_path):
    f, ref = reference
    summ = engine.run_sweep(spec.load(f), tmp_path / "two.zarr", executor="local", workers=2, log=lambda s: None)
    assert summ["executor"] == "local" and summ["workers"] == 2 and summ["done"] == 16
    assert_same_store(ref, tmp_path / "two.zarr")


def test_scheduler_address_connects_to_a_running_cluster(reference, tmp_path):
    import logging

    from dask.distributed import Client, LocalCluster

    f, ref = reference
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                      silence_logs=logging.ERROR, env=dict(engine.PINNED_ENV)) as cluster:
        with Client(cluster) as c:  # the local executor's settings: one numba thread per worker process
            assert set(c.run(lambda: __import__("numba").config.NUMBA_NUM_THREADS).values()) == {1}
        out = tmp_path / "sched.zarr"
        assert main(["sweep", str(f), "--store", str(out), "--scheduler", cluster.scheduler_address,
                     "--quiet"]) == 0
    assert_same_store(ref, out)


def test_kill_and_resume_gives_the_same_store(reference, tmp_path):
    f, ref = reference
    out = tmp_path / "killed.zarr"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT)] + [p for p in [os.environ.get("PYTHONPATH")] if p]))
    proc = subprocess.Popen([sys.executable, "-m", "shipsim.cli", "sweep", str(f), "--store", str(out), "--quiet"],
                            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    done = 0
    deadline = time.time() + 120
    try:
        while time.time() < deadline and proc.poll() is None:
            if (out / "done" / "zarr.json").is_file():
                try:
                    done = int(store.status(out)[0].sum())
                except Exception:  # noqa: BLE001 - a chunk being written: look again
                    pass
                if done >= 3:
                    break
            time.sleep(0.02)
    finally:
        os.kill(proc.pid, signal.SIGKILL)  # the sweep process itself, by its PID
        proc.wait()
    assert proc.returncode == -signal.SIGKILL, proc.stderr.read()[-2000:]
    left = int(store.status(out)[0].sum())
    assert 3 <= left < 16, left
    assert main(["sweep", str(f), "--store", str(out)]) == 2  # exists: refused without --resume
    assert main(["sweep", str(f), "--store", str(out), "--resume", "--quiet"]) == 0
    assert_same_store(ref, out)


# -- failures -----------------------------------------------------------------------------------------------
def test_a_member_that_raises_is_recorded_and_the_rest_complete(reference, tmp_path, monkeypatch, capsys):
    f, ref = reference
    sw = spec.load(f)
    bad = int(sw.member_seeds()[6])
    orig = engine.compute_member

    def flaky(cfg_dict, *a, **k):
        if cfg_dict["seed"] == bad:
            raise RuntimeError("boom:\n  the second line")
        return orig(cfg_dict, *a, **k)

    monkeypatch.setattr(engine, "compute_member", flaky)
    out = tmp_path / "fail.zarr"
    assert main(["sweep", str(f), "--store", str(out), "--progress"]) == 1
    cap = capsys.readouterr()
    assert "15/16 members done, 1 failed" in cap.out
    label = sw.label(6)
    assert f"failed: {label}" in cap.out and "RuntimeError: boom: the second line" in cap.out
    assert f"member {label} failed: RuntimeError: boom: the second line" in cap.err
    done, err = store.status(out)
    idx = sw.index(6)
    assert not done[idx] and err[idx] == "RuntimeError: boom: the second line"
    assert done.sum() == 15 and sum(1 for e in err.ravel() if e) == 1
    ds = store.open_dataset(out)
    cfg = json.loads(str(ds["config_json"].values[idx]))
    assert cfg["seed"] == bad and cfg["sea"]["sea_state"] == 3  # the member's config is kept with its error
    assert np.isnan(ds["metrics"].values[idx]).all()
    monkeypatch.setattr(engine, "compute_member", orig)
    assert main(["sweep", str(f), "--store", str(out), "--resume", "--quiet"]) == 0  # resume retries it
    assert_same_store(ref, out)


# -- the spine: a sweep reads its members' scenarios only in its builder -------------------------------------
@pytest.mark.filterwarnings("ignore")
def test_a_sweep_run_reads_scenarios_only_in_the_builders(tmp_path, monkeypatch):
    """Every attribute read of a Scenario (or one of its sections) while ``shipsim sweep`` validates and runs a tiny
    serial sweep (two members, every product a member's plan gives the store's axes of: metrics, spectrogram,
    echo) comes from the builders (issue 18, tests/test_spine.py): the engine and the store read the members'
    plans, their provenance and what spec.py hands them, never a Scenario. Recorded as test_spine.py does, by
    wrapping the models' attribute access."""
    from test_spine import record_scenario_reads

    readers = record_scenario_reads(monkeypatch)
    f = _write(tmp_path, "name: spine\n"
                         "base: {duration_s: 0.5, outputs: {figures: false}, motion: {num_frequencies: 20}}\n"
                         "grid: {sea.heading_deg: [0, 90]}\n"
                         "products: [metrics, spectrogram, echo]\n"
                         "executor: serial\n", "spine.yaml")
    out = tmp_path / "spine.zarr"
    assert main(["sweep", str(f), "--store", str(out), "--quiet"]) == 0
    monkeypatch.undo()  # the store read back below is no part of the run
    assert readers == {}, readers
    done, err = store.status(out)
    assert done.shape == (2, 1) and done.all() and not any(err.ravel())
    ds = store.open_dataset(out)
    assert [json.loads(str(c))["sea"]["heading_deg"] for c in ds["config_json"].values[:, 0]] == [0, 90]


# -- the store target and the limits ------------------------------------------------------------------------
def test_store_target_refusals(reference, tmp_path, capsys):
    f, ref = reference
    other = tmp_path / "not_a_store"
    other.mkdir()
    (other / "keep.txt").write_text("x")
    assert main(["sweep", str(f), "--store", str(other), "--overwrite"]) == 2
    assert "not a shipsim sweep store; refusing to delete it" in capsys.readouterr().err
    assert (other / "keep.txt").is_file()
    assert main(["sweep", str(f), "--store", str(ref), "--quiet"]) == 2
    assert "--resume to continue that sweep, or --overwrite" in capsys.readouterr().err
    g = _write(tmp_path, TINY.replace("seed: 11", "seed: 12"), "other.yaml")
    assert main(["sweep", str(g), "--store", str(ref), "--resume"]) == 2
    assert "made by a different sweep (seed differs)" in capsys.readouterr().err
    assert main(["sweep", str(f), "--store", str(ref), "--resume"]) == 0  # all done: nothing to run
    assert "all 16 members are done already" in capsys.readouterr().out


@pytest.mark.parametrize("limit,msg", [("store_gib: 1.0e-9", "above limits.store_gib = 1e-09"),
                                       ("hours: 1.0e-9", "above limits.hours = 1e-09")])
def test_limits_refuse_unless_asked(tmp_path, capsys, limit, msg):
    f = _write(tmp_path, TINY + f"limits: {{{limit}}}\n")
    out = tmp_path / "big.zarr"
    assert main(["sweep", str(f), "--store", str(out)]) == 2
    assert msg in capsys.readouterr().err and not out.exists()  # refused before anything is written
    assert main(["sweep", str(f), "--store", str(out), "--allow-large", "--quiet"]) == 0
    assert int(store.status(out)[0].sum()) == 16


# -- the sweep file -----------------------------------------------------------------------------------------
_BASE = "base: {duration_s: 0.5}\n"


@pytest.mark.parametrize("text,msg", [
    ("[1, 2]\n", "sweep: must be a mapping, got [1, 2]"),
    ("bogus: 1\n", "bogus: unknown key (known: base, description"),
    ("name: 'a b'\n", "name: must be a plain file name"),
    ("description: [1]\n", "description: must be a string"),
    ("base: nope_example\n", "base: nope_example: no such example scenario"),
    ("base: missing.yaml\n", "base: scenario file"),
    ("base: 5\n", "base: must be a packaged example name, a scenario file or a mapping, got 5"),
    ("base: {radar: {prf_hz: -5}}\n", "base.radar.prf_hz: must be > 0, got -5"),
    (_BASE + "overrides: [1]\n", "overrides: must be a mapping of config keys"),
    (_BASE + "overrides: {sea.heading: 3}\n", "overrides: sea.heading: unknown key (known:"),
    (_BASE + "grid: [1]\n", "grid: must be a mapping of config keys to lists of values"),
    (_BASE + "grid: {sea.heading_deg: 30}\n", "grid.sea.heading_deg: must be a list of values, got 30"),
    (_BASE + "grid: {sea.heading_deg: []}\n", "grid.sea.heading_deg: must list at least one value"),
    (_BASE + "grid: {sea.heading_deg: [0, [1]]}\n", "grid.sea.heading_deg[1]: must be a number, string"),
    (_BASE + "grid: {sea.heading_deg: [0, .nan]}\n", "grid.sea.heading_deg[1]: must be finite"),
    (_BASE + "grid: {sea.heading_deg: [0, 30, 0]}\n", "grid.sea.heading_deg[2]: duplicate value 0 (also at [0])"),
    (_BASE + "grid: {sea.heading_deg: [0, 30, 400]}\n", "grid.sea.heading_deg[2]: must be in [-360, 360], got 400"),
    (_BASE + "grid: {sea.heading: [0]}\n", "grid.sea.heading[0]: unknown key (known: "),
    (_BASE + "grid: {seed: [1, 2]}\n", "grid.seed: the member seeds come from SeedSequence(seed).spawn"),
    (_BASE + "grid: {cases: [1]}\n", "grid.cases: the cases are a store dimension"),
    (_BASE + "grid: {'': [1]}\n", "grid: a config key must be a non-empty dotted string"),
    (_BASE + "grid: {sea.sea_state: [3], ship.sea_state: [1]}\n", "grid.ship.sea_state[0]: unknown key"),
    (_BASE + "grid: {duration_s: [0.5, 1.0]}\nproducts: [metrics, spectrogram]\n",
     "grid point (duration_s=1.0): changes the pulses of the record"),
    (_BASE + "grid: {sea.spectrum: [ittc, jonswap], sea.hs_m: [2]}\n",
     "grid point (sea.spectrum='jonswap' sea.hs_m=2): sea.tp_s: spectrum 'jonswap' needs a peak period"),
    (_BASE + "zip: [1]\n", "zip: must be a mapping of group names"),
    (_BASE + "zip: {g: [1]}\n", "zip.g: must be a mapping of config keys to lists of equal length"),
    (_BASE + "zip: {seed: {sea.heading_deg: [1]}}\n", "zip.seed: the dimension name 'seed' is taken"),
    (_BASE + "zip: {'a.b': {sea.heading_deg: [1]}}\n", "zip.a.b: a group name must be a plain name"),
    (_BASE + "zip: {g: {sea.heading_deg: [0, 30], ship.speed_kn: [1]}}\n",
     "zip.g.ship.speed_kn: has 1 values, but zip.g.sea.heading_deg has 2"),
    (_BASE + "grid: {sea.heading_deg: [0]}\nzip: {g: {sea.heading_deg: [1]}}\n",
     "zip.g.sea.heading_deg: already swept by grid.sea.heading_deg"),
    (_BASE + "zip: {g: {ship.speed_kn: [1, 99]}}\n", "zip.g.ship.speed_kn[1]: must be in [0, 60], got 99"),
    (_BASE + "seeds: 0\n", "seeds: must be an integer >= 1"),
    (_BASE + "seeds: 2.5\n", "seeds: must be an integer >= 1"),
    (_BASE + "seed: -1\n", "seed: must be an integer in [0, 9223372036854775807]"),
    (_BASE + "grid: {sea.heading_deg: [0, 1, 2, 3]}\nseeds: 3000000\n", "grid: gives 12000000 members"),
    (_BASE + "products: []\n", "products: must be a non-empty list"),
    (_BASE + "products: [metrics, radargram]\n",
     "products[1]: must be one of ['metrics', 'spectrogram', 'echo', 'isar']"),
    (_BASE + "spectrogram_cases: [all]\n", "spectrogram_cases: given without 'spectrogram' in products"),
    (_BASE + "products: [spectrogram]\nspectrogram_cases: [roll]\n",
     "spectrogram_cases[0]: must be a case of the base scenario (['all']), got 'roll'"),
    (_BASE + "executor: threads\n", "executor: must be one of ['auto', 'serial', 'local']"),
    (_BASE + "workers: 0\n", "workers: must be an integer >= 1 or null"),
    (_BASE + "scheduler: localhost:8786\n", "scheduler: must be a Dask scheduler address like tcp://host:8786"),
    (_BASE + "scheduler: tcp://h:1\nexecutor: serial\n", "scheduler: given with executor: serial"),
    (_BASE + "limits: [1]\n", "limits: must be a mapping with store_gib, hours"),
    (_BASE + "limits: {disk: 1}\n", "limits.disk: unknown key (known: store_gib, hours)"),
    (_BASE + "limits: {hours: -1}\n", "limits.hours: must be a number > 0, got -1"),
])
def test_sweep_file_errors(tmp_path, capsys, text, msg):
    f = _write(tmp_path, text, "bad.yaml")
    with pytest.raises(ConfigError) as e:
        spec.load(f)
    assert msg in str(e.value), str(e.value)
    assert str(e.value).startswith(f"{f}: ") and "\n" not in str(e.value)
    assert main(["sweep", str(f), "--store", str(tmp_path / "x.zarr")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("shipsim: error: ") and msg in err and not (tmp_path / "x.zarr").exists()


def test_sweep_file_is_a_model_and_sweeps_the_course_of_a_packaged_example():
    """The sweep file's keys are SweepFile's fields (one validation language with the scenario), and a grid over
    geometry.course_deg on base: default works (the packaged examples no longer use the deprecated aspect_deg)."""
    import warnings

    from shipsim import config

    assert tuple(spec.SweepFile.model_fields) == spec.TOP_KEYS
    assert tuple(spec.Limits.model_fields) == tuple(spec.LIMITS)
    with warnings.catch_warnings():
        warnings.simplefilter("error", config.DeprecatedKeyWarning)
        sw = spec.validate({"base": "default", "overrides": {"duration_s": 0.5},
                            "grid": {"geometry.course_deg": [0, 90]}, "seeds": 2})
    assert sw.dims == ("course_deg", "seed") and sw.shape == (2, 2)
    assert [sw.member_config(i).course_deg for i in range(4)] == [0.0, 0.0, 90.0, 90.0]
    assert sw.limits == spec.LIMITS and sw.executor == "auto" and sw.products == ("metrics",)


def test_sweep_file_and_cli_errors_outside_the_file(tmp_path, capsys):
    assert main(["sweep", str(tmp_path / "none.yaml")]) == 2
    assert "sweep file not found" in capsys.readouterr().err
    (tmp_path / "dup.yaml").write_text("seeds: 1\nseeds: 2\n")
    assert main(["sweep", str(tmp_path / "dup.yaml")]) == 2
    assert "duplicate key" in capsys.readouterr().err
    f = _write(tmp_path, _BASE)
    assert main(["sweep", str(f), "--workers", "0"]) == 2
    assert "--workers: must be >= 1, got 0" in capsys.readouterr().err
    assert main(["sweep", str(f), "--scheduler", "nope"]) == 2
    assert "--scheduler: must be a Dask scheduler address" in capsys.readouterr().err
    with pytest.raises(ShipsimError, match="given with --executor serial"):
        engine.resolve_executor(spec.load(f), "serial", None, "tcp://h:1")
    assert engine.resolve_executor(spec.load(f), "auto", 2, None)[:2] == ("local", 2)
    assert engine.resolve_executor(spec.load(f), "auto", 1, None)[:2] == ("serial", 1)


# -- report, export, statistics -----------------------------------------------------------------------------
def test_report_figures_export_and_markdown(reference, tmp_path, capsys):
    _, path = reference
    out = tmp_path / "rep"
    npz = tmp_path / "tiny.npz"
    md = out / "sweep.md"
    assert main(["sweep-report", str(path), "--out", str(out), "--export", str(npz), "--markdown", str(md)]) == 0
    for name in ("tiny_extent.png", "tiny_roll_vs_pitch.png", "tiny_spectrograms.png"):
        assert (out / name).stat().st_size > 1000, name
    d = np.load(npz)  # numpy alone, no pickles
    assert d["spectrograms"].shape == (16, 1, 64, d["frame_s"].size) and d["spectrograms"].dtype == np.float32
    assert sorted(set(d["sea_state"].tolist())) == [3, 5] and set(d["heading_deg"].tolist()) == {60.0, 90.0}
    assert set(d["speed_kn"].tolist()) == {3.0, 6.0} and list(d["case"]) == ["all"] and d["ship"][0] == "lcu1610"
    ds = store.open_dataset(path)
    i = 7  # the export's row order is the store's (grid..., seed) order of the done members
    gi = tuple(d["grid_index"][i]) + (int(d["replicate"][i]),)
    assert d["seed"][i] == int(ds["member_seed"].values[gi])
    np.testing.assert_array_equal(d["spectrograms"][i, 0], ds["spectrogram"].values[gi][0])
    assert "doppler_hz" in str(d["layout"])
    text = md.read_text()
    assert "holds at 4/4 grid points" in text and "![extent](tiny_extent.png)" in text
    assert main(["sweep-report", str(path), "--out", str(out)]) == 2  # figures exist: refused without --overwrite
    assert "exists" in capsys.readouterr().err
    assert main(["sweep-report", str(tmp_path)]) == 2


def test_roll_variance_lies_within_its_chi_square_bounds(reference):
    from shipsim.sweep import report

    _, path = reference
    rows = report.variance_check(store.open_dataset(path))
    assert len(rows) == 4 and all(r["seeds"] == 4 and r["holds"] for r in rows), rows
    for r in rows:
        assert r["lo"] < r["model"] < r["hi"] and r["model"] > 0


def test_mean_square_variance_is_exact_for_random_phases():
    rng = np.random.default_rng(1)
    a, w = rng.random(6), np.sort(rng.uniform(0.5, 2.0, 6))
    t = np.arange(200) * 0.004
    ph = rng.uniform(0, 2 * np.pi, (100000, 6))
    x = (a * np.cos(ph)) @ np.cos(w[:, None] * t) - (a * np.sin(ph)) @ np.sin(w[:, None] * t)
    ms = (x**2).mean(1)
    assert ms.mean() == pytest.approx(np.sum(a**2) / 2, rel=0.01)
    assert ms.var() == pytest.approx(engine.mean_square_variance(a, w, 200, 0.004), rel=0.03)


# -- the example and packaging ------------------------------------------------------------------------------
def test_the_example_sweep_and_the_example_list():
    from shipsim import config
    from shipsim.resources import example_names, example_path

    assert example_names("sweep") == ["sweep_quick", "sweep_sea_state_heading"]
    assert "sweep_sea_state_heading" not in example_names()
    for name in example_names():  # every listed example is a scenario
        config.load(example_path(name))
    sw = spec.load(example_path("sweep_sea_state_heading"))
    assert sw.shape == (5, 7, 8) and sw.dims == ("sea_state", "heading_deg", "seed")
    assert sw.products == ("metrics", "spectrogram") and sw.base.backend == "free_space"
    assert [a.values[0] for a in sw.axes] == [(2, 3, 4, 5, 6), (0, 30, 60, 90, 120, 150, 180)]
    for name in example_names("sweep"):  # the packaged copies are the repository's
        assert (ROOT / "configs" / f"{name}.yaml").read_bytes() == example_path(name).read_bytes()
    quick = spec.load(example_path("sweep_quick"))
    assert quick.shape == (3, 3, 2) and quick.products == ("metrics", "spectrogram")


def test_config_list_shows_scenarios_only(capsys):
    assert main(["config", "--list"]) == 0
    names = capsys.readouterr().out.split()
    assert "default" in names and "sweep_sea_state_heading" not in names


def test_import_stays_light():
    code = ("import sys, shipsim, shipsim.sweep, shipsim.sweep.spec, shipsim.sweep.engine, shipsim.sweep.report, "
            "shipsim.cli; bad = [m for m in ('dask', 'distributed', 'zarr', 'xarray') if m in sys.modules]; "
            "assert not bad, bad")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT)] + [p for p in [os.environ.get("PYTHONPATH")] if p]))
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
