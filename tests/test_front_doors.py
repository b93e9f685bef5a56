"""The front doors of the newer surfaces (issue 21, sections 2, 3, 4 and 7): sweeps, user scenes, meshes, the BEM
cache, ``shipsim rao`` and the smaller checks. Each test is a hostile or careless input that got past the checks
(or crashed with a traceback) before: now one line naming the key or file, exit code 2, nothing written."""

import os
import shutil
import time
from pathlib import Path

import numpy as np
import pytest

from shipsim.cli import main
from shipsim.errors import ConfigError, ShipsimError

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
grid:
  sea.sea_state: [3, 5]
seeds: 2
seed: 7
products: [metrics, spectrogram]
executor: serial
"""


def _one_line_error(capsys, *needles):
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    for n in needles:
        assert n in err, err
    return err


@pytest.fixture
def sweep_mods():
    pytest.importorskip("dask.distributed")
    pytest.importorskip("zarr")
    from shipsim.sweep import engine, spec, store

    return engine, spec, store


# -- 2. the sweep's front door ------------------------------------------------------------------------------
def test_every_grid_point_is_planned_before_the_store_exists(sweep_mods, tmp_path, capsys):
    f = tmp_path / "blind.yaml"
    f.write_text(TINY.replace("sea.sea_state: [3, 5]", "geometry.range_m: [100, 5000]"))
    out = tmp_path / "s.zarr"
    assert main(["sweep", str(f), "--store", str(out), "--quiet"]) == 2
    _one_line_error(capsys, "grid point (geometry.range_m=100)", "blind range")
    assert not out.exists() and list(tmp_path.iterdir()) == [f]


@pytest.mark.parametrize("addr, msg", [
    ("tcp://127.0.0.1:notaport", "the port must be an integer in [1, 65535], got 'notaport'"),
    ("tcp://127.0.0.1:0", "the port must be an integer in [1, 65535], got '0'"),
    ("tcp://127.0.0.1:99999", "the port must be an integer in [1, 65535]"),
    ("tcp://:8786", "must be a Dask scheduler address"),
    ("tcp://host name:8786", "must be a Dask scheduler address"),
])
def test_a_malformed_scheduler_address_is_refused_before_anything_runs(sweep_mods, tmp_path, capsys, addr, msg):
    f = tmp_path / "t.yaml"
    f.write_text(TINY)
    out = tmp_path / "s.zarr"
    assert main(["sweep", str(f), "--store", str(out), "--scheduler", addr, "--quiet"]) == 2
    _one_line_error(capsys, "--scheduler", msg)
    assert not out.exists()


def test_an_unreachable_scheduler_is_found_within_the_timeout_before_anything_is_written(sweep_mods, tmp_path,
                                                                                        capsys, monkeypatch):
    engine, spec, _ = sweep_mods
    import socket

    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    monkeypatch.setattr(engine, "CONNECT_TIMEOUT_S", 2)
    ran = []
    monkeypatch.setattr(engine, "compute_member", lambda *a, **k: ran.append(1) or (_ for _ in ()).throw(
        AssertionError("a member ran before the scheduler was reached")))
    f = tmp_path / "t.yaml"
    f.write_text(TINY)
    out = tmp_path / "s.zarr"
    t0 = time.perf_counter()
    assert main(["sweep", str(f), "--store", str(out), "--scheduler", f"tcp://127.0.0.1:{port}", "--quiet"]) == 2
    assert time.perf_counter() - t0 < 30
    _one_line_error(capsys, "--scheduler: cannot connect to", "within 2 s")
    assert not out.exists() and not ran
    # so the same command, run again once the scheduler is up, is not refused for an existing store
    assert list(tmp_path.iterdir()) == [f]


def test_relative_file_paths_in_grid_values_resolve_against_the_sweep_file(sweep_mods, tmp_path, monkeypatch):
    _, spec, _ = sweep_mods
    d = tmp_path / "study"
    d.mkdir()
    for name, z in (("pts1.csv", 1.0), ("pts2.csv", 2.0)):
        (d / name).write_text(f"x_m,y_m,z_m,rcs_m2\n0,0,{z},10\n5,0,{z},10\n")
    (d / "sw.yaml").write_text(TINY.replace("sea.sea_state: [3, 5]", "ship.scatterers: [pts1.csv, pts2.csv]"))
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)  # the current folder holds no pts*.csv
    sw = spec.load(d / "sw.yaml")
    got = [sw.member_config(i).ship.scatterers for i in range(sw.num_members)]
    assert got == [str(d / "pts1.csv")] * 2 + [str(d / "pts2.csv")] * 2
    # overrides (dotted or nested) resolve the same way
    (d / "ov.yaml").write_text(TINY + "overrides: {ship: {scatterers: pts2.csv}}\n")
    assert spec.load(d / "ov.yaml").base.ship.scatterers == str(d / "pts2.csv")


@pytest.mark.parametrize("grid, seeds, msg", [
    ("{sea.heading_deg: %s, sea.hs_m: %s, ship.speed_kn: %s}" % (list(range(1000)), [1 + i / 100 for i in range(100)],
                                                                list(range(100))), 1, "grid points, above the limit"),
    ("{sea.heading_deg: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]}", 1000000, "members (10 grid points x 1000000 seeds)"),
    ("{sea.heading_deg: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]}", 10**30, "members"),
])
def test_a_sweep_past_the_member_limit_is_refused_in_constant_time(sweep_mods, monkeypatch, grid, seeds, msg):
    _, spec, _ = sweep_mods
    import yaml

    from shipsim.pipeline import build

    def no_plan(*a, **k):
        raise AssertionError("a grid point was planned: the limit is checked only after the points")

    monkeypatch.setattr(build, "plan", no_plan)
    user = yaml.safe_load(f"base: {{duration_s: 0.5}}\ngrid: {grid}\nseeds: {seeds}\n")
    t0 = time.perf_counter()
    with pytest.raises(ConfigError, match="above the limit") as e:
        spec.validate(user)
    assert msg in str(e.value)
    assert time.perf_counter() - t0 < 2.0


def test_two_sweeps_creating_one_new_store_one_is_refused_in_one_line(sweep_mods, tmp_path, monkeypatch, capsys):
    engine, spec, store = sweep_mods
    f = tmp_path / "t.yaml"
    f.write_text(TINY)
    out = tmp_path / "s.zarr"
    real = engine.compute_member
    state = {"other": None}

    def first_member_while_another_sweep_runs(*a, **k):
        if state["other"] is None:  # during this sweep's first member, another creates and fills the store
            monkeypatch.setattr(engine, "compute_member", real)
            state["other"] = engine.run_sweep(spec.load(f), out, log=lambda s: None)
        return real(*a, **k)

    monkeypatch.setattr(engine, "compute_member", first_member_while_another_sweep_runs)
    assert main(["sweep", str(f), "--store", str(out), "--quiet"]) == 2
    _one_line_error(capsys, str(out), "another sweep created this store meanwhile")
    assert state["other"]["done"] == 4
    done, damaged = store.verify(out)  # the other sweep's store is whole and untouched
    assert done.all() and not damaged
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]


def test_overwrite_through_a_symlink_is_refused_before_anything_runs(sweep_mods, tmp_path, capsys):
    engine, spec, store = sweep_mods
    f = tmp_path / "t.yaml"
    f.write_text(TINY.replace("seeds: 2", "seeds: 1"))
    real = tmp_path / "real.zarr"
    engine.run_sweep(spec.load(f), real, log=lambda s: None)
    link = tmp_path / "link.zarr"
    link.symlink_to(real)
    t0 = time.perf_counter()
    assert main(["sweep", str(f), "--store", str(link), "--overwrite", "--quiet"]) == 2
    _one_line_error(capsys, "link.zarr: is a symbolic link")
    assert time.perf_counter() - t0 < 5
    assert store.is_store(real) and store.verify(real)[0].all()


def _chunk_files(path, var):
    return sorted(p for p in (Path(path) / var).rglob("*") if p.is_file() and p.name != "zarr.json")


@pytest.mark.parametrize("damage", ["delete", "truncate", "zero"])
def test_a_damaged_member_is_rerun_on_resume_and_refused_by_the_report(sweep_mods, tmp_path, capsys, damage):
    engine, spec, store = sweep_mods
    f = tmp_path / "t.yaml"
    f.write_text(TINY)
    ref = tmp_path / "ref.zarr"
    engine.run_sweep(spec.load(f), ref, log=lambda s: None)
    bad = tmp_path / "bad.zarr"
    shutil.copytree(ref, bad)
    chunk = _chunk_files(bad, "metrics")[2]
    if damage == "delete":
        chunk.unlink()
    elif damage == "truncate":
        chunk.write_bytes(chunk.read_bytes()[: len(chunk.read_bytes()) // 2])
    else:
        chunk.write_bytes(b"\0" * len(chunk.read_bytes()))
    done, damaged = store.verify(bad)
    assert len(damaged) == 1 and done.sum() == 3
    assert main(["sweep-report", str(bad), "--export", str(tmp_path / "x.npz"), "--out", str(tmp_path / "fig")]) == 2
    _one_line_error(capsys, "1 member(s) marked done do not verify", "--resume")
    assert not (tmp_path / "x.npz").exists()
    logs = []
    summ = engine.run_sweep(spec.load(f), bad, resume=True, log=logs.append)
    assert summ["ran"] == 1 and summ["done"] == 4
    assert any("do not verify against their checksum" in s for s in logs)
    a, b = store.open_dataset(ref), store.open_dataset(bad)
    np.testing.assert_array_equal(a["metrics"].values, b["metrics"].values)
    assert store.verify(bad)[1] == []


# -- 3. user scenes -----------------------------------------------------------------------------------------
@pytest.fixture
def user_scene(tmp_path):
    """A user's scene folder (the packaged landing craft written by write_scene) and a scenario using it."""
    from shipsim.rt.scenefile import write_scene

    folder = tmp_path / "myscene"
    xml = write_scene(folder, xml_name="scene.xml")
    return folder, xml


def _scenario(tmp_path, xml, reflect=True, name="sc"):
    p = tmp_path / f"{name}.yaml"
    p.write_text(f"duration_s: 0.2\nbackend: sionna\nscene: {xml}\nsea: {{reflect: {str(reflect).lower()}}}\n")
    return p


def _validate_refuses(capsys, scenario, *needles):
    assert main(["validate", str(scenario)]) == 2
    err = _one_line_error(capsys, *needles)
    assert "root:" not in err and "secret-contents" not in err  # never a file's contents
    return err


def test_a_user_scene_under_its_own_folder_is_valid(user_scene, tmp_path, capsys):
    folder, xml = user_scene
    assert main(["validate", str(_scenario(tmp_path, xml))]) == 0


@pytest.mark.parametrize("value", ["/etc/passwd", "../x/secret.ply", "meshes/../../x/secret.ply", "$f"])
def test_a_scene_naming_a_file_outside_its_folder_is_refused_before_mitsuba(user_scene, tmp_path, capsys, value):
    folder, xml = user_scene
    (tmp_path / "x").mkdir()
    (tmp_path / "x" / "secret.ply").write_text("secret-contents\n")
    text = xml.read_text().replace('value="meshes/sea.ply"', f'value="{value}"')
    if value == "$f":
        text = text.replace("<scene version=\"2.1.0\">", "<scene version=\"2.1.0\">\n<default name=\"f\" "
                                                          "value=\"/etc/passwd\"/>")
    (folder / "bad.xml").write_text(text)
    _validate_refuses(capsys, _scenario(tmp_path, folder / "bad.xml"), "outside the scene's folder")


def test_a_symlink_out_of_the_scene_folder_and_an_include_of_a_system_file_are_refused(user_scene, tmp_path,
                                                                                       capsys):
    folder, xml = user_scene
    secret = tmp_path / "secret.ply"
    secret.write_text("secret-contents\n")
    (folder / "meshes" / "link.ply").symlink_to(secret)
    bad = folder / "link.xml"
    bad.write_text(xml.read_text().replace("meshes/sea.ply", "meshes/link.ply"))
    _validate_refuses(capsys, _scenario(tmp_path, bad), "outside the scene's folder")
    inc = folder / "inc.xml"
    inc.write_text(xml.read_text().replace("</scene>", '<include filename="/etc/passwd"/>\n</scene>'))
    _validate_refuses(capsys, _scenario(tmp_path, inc, name="inc"), "<include> file '/etc/passwd'",
                      "outside the scene's folder")


BOMB = ('<?xml version="1.0"?>\n<!DOCTYPE scene [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;">'
        '<!ENTITY c "&b;&b;&b;&b;&b;&b;&b;&b;&b;&b;"><!ENTITY d "&c;&c;&c;&c;&c;&c;&c;&c;&c;&c;">]>\n'
        '<scene version="2.1.0"><string name="x" value="&d;"/></scene>\n')


@pytest.mark.parametrize("content, msg", [
    (b"this is not xml at all <", "not well-formed XML (line 1"),
    (b'<scene version="2.1.0"><shape type="ply" id="mesh-sea">\xff\xfe</shape></scene>', "not a text file in UTF-8"),
    (b'<?xml version="1.0"?>\n<!DOCTYPE scene [<!ENTITY x SYSTEM "file:///etc/passwd">]>\n'
     b'<scene version="2.1.0"><string name="n" value="&x;"/></scene>', "DOCTYPE or entity declaration"),
    (BOMB.encode(), "DOCTYPE or entity declaration"),
    (b'<scene version="2.1.0" xmlns:xi="http://www.w3.org/2001/XInclude"><xi:include href="/etc/passwd" '
     b'parse="text"/></scene>', "XInclude is not allowed"),
    (b'<notascene/>', "the root element must be <scene>"),
])
def test_malformed_scene_files_are_one_line(user_scene, tmp_path, capsys, content, msg):
    folder, _ = user_scene
    bad = folder / "bad.xml"
    bad.write_bytes(content)
    _validate_refuses(capsys, _scenario(tmp_path, bad, reflect=False), f"scene: {bad}", msg)


def test_a_scene_without_the_sea_and_sea_reflect_is_refused_by_validate(user_scene, tmp_path, capsys):
    import re

    folder, xml = user_scene
    nosea = folder / "nosea.xml"
    nosea.write_text(re.sub(r'<shape type="ply" id="mesh-sea">.*?</shape>', "", xml.read_text(), flags=re.S))
    _validate_refuses(capsys, _scenario(tmp_path, nosea), "has no sea shape", "sea.reflect")
    assert main(["validate", str(_scenario(tmp_path, nosea, reflect=False, name="dry"))]) == 0


def test_a_ply_declaring_4e9_vertices_is_refused_by_validate(user_scene, tmp_path, capsys):
    folder, xml = user_scene
    (folder / "meshes" / "huge.ply").write_bytes(
        b"ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\n"
        b"property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n" + b"\0" * 64)
    big = folder / "big.xml"
    big.write_text(xml.read_text().replace("meshes/sea.ply", "meshes/huge.ply"))
    _validate_refuses(capsys, _scenario(tmp_path, big), "declares 4000000000 vertices, above the limit")
    # and a header that promises more than the file holds
    (folder / "meshes" / "cut.ply").write_bytes(
        b"ply\nformat binary_little_endian 1.0\nelement vertex 1000\nproperty float x\nproperty float y\n"
        b"property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n" + b"\0" * 64)
    cut = folder / "cut.xml"
    cut.write_text(xml.read_text().replace("meshes/sea.ply", "meshes/cut.ply"))
    _validate_refuses(capsys, _scenario(tmp_path, cut, name="cut"), "truncated")
