"""shipsim plot and foreign or damaged files (issue 21, section 5): one line naming the file and what is missing,
exit code 2, no traceback, nothing drawn."""

from __future__ import annotations

import shutil

import h5py
import pytest

from shipsim.cli import main

from helpers import run_yaml

TINY = """name: tiny
duration_s: 0.6
motion: {num_frequencies: 30}
radar: {noise: false}
outputs: {figures: false}
"""


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    return run_yaml(tmp_path_factory.mktemp("plot"), TINY, "tiny")


def _plot(path, out, capsys):
    capsys.readouterr()
    code = main(["plot", str(path), "--out", str(out)])
    err = capsys.readouterr().err
    return code, err


def _copy(result, tmp_path, name="x.nc"):
    p = tmp_path / name
    shutil.copy(result, p)
    return p


@pytest.mark.filterwarnings("ignore:Degrees of freedom")
def test_a_good_result_plots(result, tmp_path, capsys):
    code, err = _plot(result, tmp_path / "ok", capsys)
    assert code == 0, err
    assert len(list((tmp_path / "ok").iterdir())) == 3


@pytest.mark.parametrize("attr,want", [
    ("{}", "its resolved scenario (resolved_config_json) has no name: not a complete shipsim result"),
    ("not json {", "its resolved_config_json attribute is not JSON (a damaged or foreign file)"),
    ("[1, 2]", "its resolved_config_json attribute is not a mapping (a damaged or foreign file)"),
])
def test_a_damaged_or_foreign_config_attribute_is_one_line(result, tmp_path, capsys, attr, want):
    p = _copy(result, tmp_path)
    with h5py.File(p, "a") as f:
        f.attrs["resolved_config_json"] = attr
    code, err = _plot(p, tmp_path / "out", capsys)
    assert code == 2 and err == f"shipsim: error: {p}: {want}\n", err
    assert not (tmp_path / "out").exists()


def test_a_result_with_its_spectrogram_removed_is_one_line(result, tmp_path, capsys):
    p = _copy(result, tmp_path)
    with h5py.File(p, "a") as f:
        del f["spectrogram"]
    code, err = _plot(p, tmp_path / "out", capsys)
    assert code == 2 and err.startswith(f"shipsim: error: {p}: no spectrogram variable: not a complete shipsim "
                                        "result"), err
    assert err.count("\n") == 1 and not (tmp_path / "out").exists()


def test_a_netcdf_of_another_program_is_one_line(tmp_path, capsys):
    import h5netcdf

    p = tmp_path / "other.nc"
    with h5netcdf.File(p, "w") as f:
        f.dimensions = {"x": 3}
        v = f.create_variable("temperature", ("x",), float)
        v[:] = [1.0, 2.0, 3.0]
        f.attrs["resolved_config_json"] = "{}"
    code, err = _plot(p, tmp_path / "out", capsys)
    assert code == 2 and "has no name: not a complete shipsim result" in err and err.count("\n") == 1
    q = tmp_path / "plain.nc"
    with h5netcdf.File(q, "w") as f:
        f.dimensions = {"x": 1}
    code, err = _plot(q, tmp_path / "out", capsys)
    assert code == 2 and err == f"shipsim: error: {q}: not a shipsim result file (no resolved_config_json attribute)\n"


def test_a_stored_scenario_that_no_longer_validates_is_one_line(result, tmp_path, capsys):
    import json

    p = _copy(result, tmp_path)
    with h5py.File(p, "a") as f:
        cfg = json.loads(f.attrs["resolved_config_json"])
        cfg["sea"]["spectrum"] = "no_such_spectrum"
        f.attrs["resolved_config_json"] = json.dumps(cfg)
    code, err = _plot(p, tmp_path / "out", capsys)
    assert code == 2 and err.startswith(f"shipsim: error: {p}: its resolved scenario does not validate: "
                                        "sea.spectrum: must be one of"), err
    assert err.count("\n") == 1
