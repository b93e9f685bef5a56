"""A non-editable install (a wheel built from this tree, installed into another folder) runs every README command
from another working directory: it finds its scenes, meshes and example scenarios as package data."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("wheel")
    wheels, target = tmp / "wheels", tmp / "site"
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(wheels), str(ROOT)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-2000:]
    whl = next(wheels.glob("shipsim-*.whl"))
    r = subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(target), str(whl)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-2000:]
    work = tmp / "elsewhere"
    work.mkdir()
    return target, work


def _shipsim(installed, *args, timeout=600):
    target, work = installed
    code = ("import sys; sys.path.insert(0, sys.argv[1]); import shipsim; "
            "assert shipsim.__file__.startswith(sys.argv[1]), shipsim.__file__; "
            "from shipsim.cli import main; sys.exit(main(sys.argv[2:]))")
    env = dict(os.environ)
    env.pop("PYTHONPATH", None)
    return subprocess.run([sys.executable, "-c", code, str(target), *args], cwd=work, capture_output=True, text=True,
                          timeout=timeout, env=env)


def test_wheel_has_the_package_data(installed):
    target, _ = installed
    data = target / "shipsim" / "data"
    for rel in ("scenes/landing_craft.xml", "scenes/meshes/lcu1610.ply", "scenes/meshes/sea.ply",
                "configs/default.yaml", "configs/paper_sea_state_4.yaml"):
        assert (data / rel).is_file(), rel
    # the benchmarks are in the wheel; the doc-writing studies (the repository's studies/) are not
    assert sorted(p.name for p in (target / "shipsim" / "studies").glob("*.py")) == [
        "__init__.py", "accuracy.py", "bench.py", "clutter_bench.py", "po_limit.py", "progress.py"]
    assert not (target / "studies").exists()


def test_wheel_runs_the_readme_commands(installed):
    _, work = installed
    r = _shipsim(installed, "run", "default", "--out", "results", "--overwrite", "--quiet")
    assert r.returncode == 0, r.stderr[-2000:]
    assert (work / "results" / "default.nc").is_file() and (work / "results" / "default_spectrograms.png").is_file()
    r = _shipsim(installed, "validate", "paper_sea_state_4")
    assert r.returncode == 0 and "valid" in r.stdout, r.stderr
    r = _shipsim(installed, "plot", "results/default.nc", "--out", "replot")
    assert r.returncode == 0 and (work / "replot" / "default_radar.png").is_file(), r.stderr[-2000:]
    r = _shipsim(installed, "bench", "motion", "--quick")
    assert r.returncode == 0, r.stderr[-2000:]
    # the doc-writing studies are the checkout's (python -m studies.results): a one-line pointer, exit 2
    r = _shipsim(installed, "results", "--quick", "--out", "docs_out")
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr[-2000:]
    assert "python -m studies.results --out docs_out --quick" in r.stderr and not (work / "docs_out").exists()
    # regenerating the packaged RAO table never writes into the installed package
    table = installed[0] / "shipsim" / "data" / "rao" / "lcu1610_bem.csv"
    before = table.read_bytes()
    r = _shipsim(installed, "rao", "--default")
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr[-2000:]
    assert "never writes into it" in r.stderr or "Capytaine is not installed" in r.stderr, r.stderr
    r = _shipsim(installed, "rao", "--default", "--out", str(table), "--overwrite")
    assert r.returncode == 2 and table.read_bytes() == before, r.stderr[-2000:]
    r = _shipsim(installed, "scene", "--out", "myscene")
    assert r.returncode == 0 and (work / "myscene" / "landing_craft.xml").is_file(), r.stderr[-2000:]


@pytest.mark.rt
def test_wheel_runs_a_sionna_scenario(installed):
    _, work = installed
    (work / "rt.yaml").write_text("backend: sionna\nduration_s: 0.1\nsea: {reflect: true}\noutputs: {figures: false}\n"
                                  "processing: {spectrogram_length: 16, spectrogram_hop: 4, spectrogram_nfft: 32}\n")
    r = _shipsim(installed, "run", "rt.yaml", "--out", "rt_out", "--quiet")
    assert r.returncode == 0, r.stderr[-2000:]
    assert (work / "rt_out" / "rt.nc").is_file()
