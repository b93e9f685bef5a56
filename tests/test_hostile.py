"""Hostile input and output safety (issue 9): one test per class, several examples each. Every refusal is one line,
exit code 2, before the first pulse; nothing is written outside --out; nothing is replaced unasked; nothing hangs."""

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from shipsim import io
from shipsim.cli import main
from shipsim.errors import ConfigError, ShipsimError

ROOT = Path(__file__).resolve().parents[1]
TINY = ("duration_s: 0.2\nmotion: {num_frequencies: 20}\noutputs: {figures: false}\n"
        "processing: {spectrogram_length: 16, spectrogram_hop: 4, spectrogram_nfft: 32}\n")


def _refused(capsys, argv, msg):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert msg in err, err
    assert err.count("\n") == 1 and "Traceback" not in err
    return err


def _tree(root):
    return sorted(str(p.relative_to(root)) for p in Path(root).rglob("*"))


# -- data loss ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["../../escaped", "/abs/dir/x", "sub/x", "", "a\x00b", "x" * 300, ".hidden",
                                  "a b", "..", "~root"])
def test_result_name_never_leaves_out(tmp_path, capsys, name):
    import yaml

    sub = tmp_path / "sub" / "deeper"
    sub.mkdir(parents=True)
    p = sub / "s.yaml"
    p.write_text(yaml.safe_dump({"name": name}) + TINY)
    before = _tree(tmp_path)
    _refused(capsys, ["run", str(p), "--out", str(sub / "out"), "--quiet", "--overwrite"], "name: must be a")
    assert _tree(tmp_path) == before  # nothing written anywhere
    assert not Path("/abs").exists()


def test_two_writers_never_replace_each_other(tmp_path):
    """Two writers race for one name without --overwrite: exactly one wins, the other gets a one-line error, and
    the file holds the winner's bytes (create-if-absent by os.link)."""
    target = tmp_path / "r.nc"
    barrier = threading.Barrier(2)
    results = {}

    def writer(tag):
        def w(tmp):
            barrier.wait()  # both have passed the existence check and written their temporaries
            Path(tmp).write_bytes(tag.encode() * 1000)
            time.sleep(0.05)
        try:
            io.atomic_write(target, w)
            results[tag] = "ok"
        except ShipsimError as e:
            results[tag] = str(e)
    for _ in range(5):
        if target.exists():
            target.unlink()
        results.clear()
        th = [threading.Thread(target=writer, args=(t,)) for t in "AB"]
        [t.start() for t in th]
        [t.join() for t in th]
        winners = [k for k, v in results.items() if v == "ok"]
        assert len(winners) == 1, results
        loser = "B" if winners[0] == "A" else "A"
        assert "exists" in results[loser] and "\n" not in results[loser]
        assert target.read_bytes() == winners[0].encode() * 1000
        assert not list(tmp_path.glob(".*.tmp"))


def test_ctrl_c_during_the_write_stops_and_keeps_the_previous_result(tmp_path):
    """SIGINT arrives while the writer runs (as HDF5 would swallow it): the run stops with 130 after the writer
    returns, the previous file is intact and the temporary is gone."""
    target = tmp_path / "r.nc"
    target.write_bytes(b"previous")
    code = f"""
import os, signal, sys
from pathlib import Path
from shipsim import io
def writer(tmp):
    Path(tmp).write_bytes(b"half")
    os.kill(os.getpid(), signal.SIGINT)   # Ctrl-C mid-write
    Path(tmp).write_bytes(b"half-and-more")
try:
    io.atomic_write({str(target)!r}, writer, overwrite=True)
except KeyboardInterrupt:
    sys.exit(130)
sys.exit(0)
"""
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert r.returncode == 130, r.stderr
    assert target.read_bytes() == b"previous"
    assert not list(tmp_path.glob(".*.tmp"))


@pytest.mark.parametrize("figures", ["false", "true"])  # true: the run draws its figures after its pulses
def test_ctrl_c_during_a_run_exits_130_and_leaves_nothing(tmp_path, figures):
    p = tmp_path / "s.yaml"
    # a record long enough that the run is still going when Ctrl-C comes (60 s of it now took about a second, and
    # the signal sometimes arrived after the run had finished)
    p.write_text(f"duration_s: 1200\nmotion: {{num_frequencies: 50}}\noutputs: {{figures: {figures}}}\n")
    out = tmp_path / "o"
    proc = subprocess.Popen([sys.executable, "-m", "shipsim", "run", str(p), "--out", str(out), "--quiet"],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    while time.time() < deadline and not (out.exists() and list(out.glob(".*.tmp"))):
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    left = sorted(q.name for q in out.iterdir()) if out.exists() else []
    assert left == [], left


def test_a_swallowed_ctrl_c_still_stops_the_run_at_the_next_block(monkeypatch):
    """A Ctrl-C whose KeyboardInterrupt was lost (raised inside a __del__, or inside an HDF5 callback, which
    swallows it) is remembered by the command's handler, and the progress callback between blocks raises it
    again; without a Ctrl-C the callback does nothing of the kind."""
    from shipsim import cli

    monkeypatch.setattr(cli, "_CTRL_C_SEEN", False)  # restored to False after the test, whatever happens here
    bar = cli._Bar("x", enabled=False)
    bar(0, 10)
    with pytest.raises(KeyboardInterrupt):
        cli._on_ctrl_c(2, None)
    assert cli._CTRL_C_SEEN
    with pytest.raises(KeyboardInterrupt):
        bar(1, 10)
    cli._CTRL_C_SEEN = False
    bar(2, 10)


def test_a_new_command_forgets_an_earlier_ctrl_c(monkeypatch, capsys):
    """main() called again in one process (a notebook, a test) starts with no Ctrl-C remembered: a run would
    otherwise stop at its first block for a Ctrl-C of an earlier command."""
    from shipsim import cli

    monkeypatch.setattr(cli, "_CTRL_C_SEEN", True)
    assert cli.main(["backends"]) == 0
    assert not cli._CTRL_C_SEEN


def test_an_interrupted_command_leaves_ctrl_c_working_in_its_process(monkeypatch, capsys):
    """main() stopped by Ctrl-C returns 130 and puts the SIGINT handler back as it found it (it ignores further
    Ctrl-Cs only while it ends): a second command in the same process can still be stopped."""
    import signal

    from shipsim import cli

    def stopped(args):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "cmd_backends", stopped)
    before = signal.getsignal(signal.SIGINT)
    assert cli.main(["backends"]) == 130
    assert "shipsim: interrupted" in capsys.readouterr().err
    assert signal.getsignal(signal.SIGINT) is before


def test_stale_temporaries_of_a_killed_run_are_removed(tmp_path):
    target = tmp_path / "r.nc"
    stale = tmp_path / ".r.nc.999999.abcd.tmp"  # left by a kill -9 (no such process)
    stale.write_bytes(b"x")
    old = time.time() - 3600
    os.utime(stale, (old, old))
    io.atomic_write(target, lambda tmp: Path(tmp).write_bytes(b"new"))
    assert not stale.exists() and target.read_bytes() == b"new"


@pytest.mark.parametrize("umask,mode", [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_files_follow_the_umask(tmp_path, umask, mode):
    old = os.umask(umask)
    try:
        p = io.atomic_write(tmp_path / f"f{umask}.txt", lambda tmp: Path(tmp).write_text("x"))
    finally:
        os.umask(old)
    assert p.stat().st_mode & 0o777 == mode


# -- hangs and memory --------------------------------------------------------------------------------------------
BOMB = ('a: &a ["l","l","l","l","l","l","l","l","l"]\nb: &b [*a,*a,*a,*a,*a,*a,*a,*a,*a]\n'
        'c: &c [*b,*b,*b,*b,*b,*b,*b,*b,*b]\nd: &d [*c,*c,*c,*c,*c,*c,*c,*c,*c]\n'
        'e: &e [*d,*d,*d,*d,*d,*d,*d,*d,*d]\nf: &f [*e,*e,*e,*e,*e,*e,*e,*e,*e]\n'
        'g: &g [*f,*f,*f,*f,*f,*f,*f,*f,*f]\nh: &h [*g,*g,*g,*g,*g,*g,*g,*g,*g]\n')


@pytest.mark.parametrize("where", ["scenario", "scatterers", "value"])
def test_alias_bombs_are_refused_fast(tmp_path, capsys, where):
    t0 = time.perf_counter()
    if where == "scenario":
        p = tmp_path / "s.yaml"
        p.write_text(BOMB)
        _refused(capsys, ["validate", str(p)], "alias expansion exceeds")
    elif where == "scatterers":
        sc = tmp_path / "pts.yaml"
        sc.write_text(BOMB + "scatterers: *h\n")
        p = tmp_path / "s.yaml"
        p.write_text(f"ship: {{scatterers: {sc}}}\n")
        _refused(capsys, ["validate", str(p)], "alias expansion exceeds")
    else:  # a small alias tree as a key's value: refused by type, the message is cut to 80 characters
        p = tmp_path / "s.yaml"
        p.write_text('a: &a [1, 2, 3, 4, 5, 6, 7, 8]\nb: &b [*a, *a, *a, *a, *a, *a, *a, *a]\nseed: [*b, *b, *b]\n'
                     .replace("a: &a", "x_: &a").replace("b: &b", "y_: &b"))
        err = _refused(capsys, ["validate", str(p)], "seed: must be an integer, got [[[1, 2, 3")
        assert len(err) < 400
    assert time.perf_counter() - t0 < 10


# -- wrong results with exit 0 ------------------------------------------------------------------------------------
@pytest.mark.parametrize("text,msg", [
    ("sea: {hs_m: 1.0e6}\n", "sea.hs_m: must be <= 30, got 1000000.0"),
    ("sea: {spreading: cos2s, spreading_s: 1.0e300}\n", "sea.spreading_s: must be <= 1000"),
    ("sea: {spectrum: jonswap, tp_s: 1.0e5, sea_state: null, hs_m: 2}\n", "sea.tp_s: must be <= 40"),
    ("duration_s: 1\nduration_s: 2\n", "duplicate key 'duration_s' (first on line 1)"),
    ("radar: {carrier_hz: 40.0e6, bandwidth_hz: 100.0e6}\n", "radar.carrier_hz: must be above half the LFM"),
    ("ship: {hull_mesh: missing.ply}\n", "missing.ply: file not found"),
    ("cases: []\n", "cases: must list at least one case"),
])
def test_physically_impossible_input_is_refused(tmp_path, capsys, text, msg):
    p = tmp_path / "s.yaml"
    p.write_text(text)
    _refused(capsys, ["validate", str(p)], msg)


def test_table_and_csv_defects(tmp_path, capsys):
    from shipsim.motion.rao import load_rao_table
    from shipsim.ship.scatterers import load_scatterers

    head = "omega_rad_s,heading_deg,dof,amplitude_si,phase_deg\n"
    bad = tmp_path / "big.csv"
    bad.write_text(head + "0.5,0,heave,1e300,0\n0.6,0,heave,1,0\n")
    with pytest.raises(ConfigError, match=r"big.csv:2: column amplitude_si is implausibly large"):
        load_rao_table(bad)
    per = tmp_path / "per.csv"
    per.write_text(head + "0.5,0,heave,1,0\n0.6,0,heave,1,0\n0.5,360,heave,1,0\n0.6,360,heave,1,0\n")
    with pytest.raises(ConfigError, match=r"per.csv:4: heading 360 deg is the same direction as 0 deg on line 2"):
        load_rao_table(per)
    dup = tmp_path / "dup.csv"
    dup.write_text("x_m,x_m,y_m,z_m,rcs_m2\n1,2,0,3,1\n")
    with pytest.raises(ConfigError, match=r"dup.csv:1: duplicated column 'x_m'"):
        load_scatterers(dup)
    rdup = tmp_path / "rdup.csv"
    rdup.write_text("omega_rad_s,heading_deg,dof,dof,amplitude_si,phase_deg\n")
    with pytest.raises(ConfigError, match=r"rdup.csv:1: duplicated column 'dof'"):
        load_rao_table(rdup)
    # Excel's UTF-8 byte-order mark is accepted
    bom = tmp_path / "bom.csv"
    bom.write_bytes("\ufeffx_m,y_m,z_m,rcs_m2\n1,0,3,1\n".encode("utf-8"))
    assert len(load_scatterers(bom)) == 1
    rbom = tmp_path / "rbom.csv"
    rbom.write_bytes(("\ufeff" + head + "0.5,0,heave,1,0\n0.6,0,heave,1,0\n").encode("utf-8"))
    assert load_rao_table(rbom) is not None
    yd = tmp_path / "pts.yaml"
    yd.write_text("scatterers:\n  - {x_m: 0, x_m: 1, y_m: 0, z_m: 3, rcs_m2: 1}\n")
    with pytest.raises(ConfigError, match=r"pts.yaml:2: duplicate key 'x_m'"):
        load_scatterers(yd)


# -- tracebacks where a one-line error belongs ---------------------------------------------------------------
def test_unreadable_and_malformed_scenario_files(tmp_path, capsys):
    latin = tmp_path / "latin.yaml"
    latin.write_bytes("name: caf\xe9\n".encode("latin-1"))
    _refused(capsys, ["validate", str(latin)], "latin.yaml: scenario file is not UTF-8 text")
    folder = tmp_path / "dir.yaml"
    folder.mkdir()
    _refused(capsys, ["validate", str(folder)], "dir.yaml: scenario file is not a regular file")
    deep = tmp_path / "deep.yaml"
    deep.write_text("a: " + "[" * 5000 + "]" * 5000 + "\n")
    _refused(capsys, ["validate", str(deep)], "nested deeper than 64 levels")
    for text, msg in (("duration_s: 1.0e308\n", "pulses, above the limit 5000000"),
                      ("seed: 18446744073709551616\n", "seed: must be in [0, 9223372036854775807]"),
                      ("seed: -1\n", "seed: must be in [0, "), ("- 1\n- 2\n", "scenario must be a mapping"),
                      ("sea: 5\n", "sea: must be a mapping, got 5")):
        p = tmp_path / "s.yaml"
        p.write_text(text)
        _refused(capsys, ["validate", str(p)], msg)


def test_bad_out_folders(tmp_path, capsys):
    p = tmp_path / "s.yaml"
    p.write_text(TINY)
    f = tmp_path / "afile"
    f.write_text("x")
    _refused(capsys, ["run", str(p), "--out", str(f), "--quiet"], "exists and is not a folder")
    _refused(capsys, ["run", str(p), "--out", str(f / "below"), "--quiet"], "is a file, not a folder")
    assert f.read_text() == "x"


def test_scene_command_refuses_nan_and_writes_nothing(tmp_path, capsys):
    _refused(capsys, ["scene", "--out", str(tmp_path / "sc"), "--frequency-hz", "nan"],
             "--frequency-hz: must be finite, got nan")
    assert not (tmp_path / "sc").exists()


# -- fuzz -----------------------------------------------------------------------------------------------------------
def _random_value(rng, depth=0):
    k = rng.integers(12)
    return [lambda: int(rng.integers(-10**6, 10**6)), lambda: float(rng.normal() * 10.0 ** int(rng.integers(-3, 12))),
            lambda: float("nan"), lambda: float("inf"), lambda: None, lambda: bool(rng.integers(2)),
            lambda: "".join(rng.choice(list("ab./\\_-: 0\x00é"), int(rng.integers(0, 12)))),
            lambda: [_random_value(rng, depth + 1) for _ in range(int(rng.integers(0, 3)))] if depth < 3 else 1,
            lambda: {"k": _random_value(rng, depth + 1)} if depth < 3 else 2, lambda: 2**70, lambda: "3e9",
            lambda: -0.0][k]()


def test_fuzz_validate_never_tracebacks_hangs_or_writes(tmp_path):
    """Seeded random scenario documents (valid keys with random values, unknown keys, random nesting) through
    'shipsim validate' for a bounded time: exit 0 or 2, one line on stderr, nothing written, each within 20 s."""
    import yaml

    from shipsim import config

    rng = np.random.default_rng(20261213)
    sections = config.defaults()
    keys = [(s, k) for s, v in sections.items() if isinstance(v, dict) for k in v] + [(None, k) for k in sections]
    work = tmp_path / "work"
    work.mkdir()
    t_end = time.perf_counter() + 40.0
    n = 0
    codes = set()
    while time.perf_counter() < t_end and n < 120:
        doc = {}
        for _ in range(int(rng.integers(1, 5))):
            s, k = keys[int(rng.integers(len(keys)))]
            if rng.random() < 0.1:
                k = k + "_x"
            val = _random_value(rng)
            if s is None:
                doc[k] = val
            else:
                doc.setdefault(s, {}) if isinstance(doc.get(s), dict) else doc.__setitem__(s, {})
                doc[s][k] = val
        p = tmp_path / f"f{n}.yaml"
        p.write_text(yaml.safe_dump(doc, allow_unicode=True))
        before = _tree(work)
        t0 = time.perf_counter()
        r = subprocess.run([sys.executable, "-c", "import sys; from shipsim.cli import main; "
                            "sys.exit(main(['validate', sys.argv[1]]))", str(p)], cwd=work, capture_output=True,
                           text=True, timeout=60) if n % 20 == 0 else None
        if r is not None:  # a real process now and then (exit code, stderr)
            assert r.returncode in (0, 2) and "Traceback" not in r.stderr, (doc, r.stderr)
            codes.add(r.returncode)
        else:
            import contextlib
            import io as _io

            buf = _io.StringIO()
            with contextlib.redirect_stderr(buf), contextlib.redirect_stdout(_io.StringIO()):
                cwd = os.getcwd()
                os.chdir(work)
                try:
                    rc = main(["validate", str(p)])
                finally:
                    os.chdir(cwd)
            assert rc in (0, 2), doc
            codes.add(rc)
            if rc == 2:
                assert buf.getvalue().count("\n") == 1, (doc, buf.getvalue())
        assert time.perf_counter() - t0 < 20, doc
        assert _tree(work) == before
        n += 1
    assert n >= 30 and 2 in codes


def test_a_cad_fine_hull_mesh_is_refused_before_its_point_visibility_test(tmp_path, capsys):
    """A hull of ship size from a CAD export (here a 40 x 8 x 4 m box of 0.16 m triangles, about 60 000 faces above
    the waterline) would make its points' visibility test samples x faces = some 1e9-1e10 ray-triangle tests
    (numpy: an hour; the old fixed chunk of 4096 rays x every face: gigabytes): refused in the plan, one line
    naming ship.hull and the work, exit 2, within seconds."""
    import time

    from shipsim.ship.mesh import write_ply

    nx, ny, nz = 250, 50, 25  # a box surface of quads split in two
    xs, ys, zs = np.linspace(-20, 20, nx + 1), np.linspace(-4, 4, ny + 1), np.linspace(-1, 3, nz + 1)
    verts, faces = [], []

    def panel(P):  # P [a+1, b+1, 3] grid of vertices, outward winding by construction of the caller
        a, b = P.shape[0] - 1, P.shape[1] - 1
        base = sum(len(v) for v in verts)
        verts.append(P.reshape(-1, 3))
        idx = np.arange((a + 1) * (b + 1)).reshape(a + 1, b + 1) + base
        q = np.stack([idx[:-1, :-1], idx[1:, :-1], idx[1:, 1:], idx[:-1, 1:]], -1).reshape(-1, 4)
        faces.append(np.concatenate([q[:, [0, 1, 2]], q[:, [0, 2, 3]]]))

    g = np.meshgrid
    X, Y = g(xs, ys, indexing="ij")
    panel(np.stack([X, Y, np.full_like(X, 3.0)], -1))  # deck
    panel(np.stack([X, Y, np.full_like(X, -1.0)], -1)[:, ::-1])  # bottom
    X, Z = g(xs, zs, indexing="ij")
    panel(np.stack([X, np.full_like(X, 4.0), Z], -1)[:, ::-1])  # port
    panel(np.stack([X, np.full_like(X, -4.0), Z], -1))  # starboard
    Y, Z = g(ys, zs, indexing="ij")
    panel(np.stack([np.full_like(Y, 20.0), Y, Z], -1))  # bow
    panel(np.stack([np.full_like(Y, -20.0), Y, Z], -1)[:, ::-1])  # stern
    mesh = tmp_path / "cad_hull.ply"
    write_ply(mesh, np.concatenate(verts), np.concatenate(faces))
    sc = tmp_path / "s.yaml"
    sc.write_text(f"ship: {{hull: {mesh}, rao: closed_form, scatterers: hull}}\nduration_s: 1\n")
    t0 = time.perf_counter()
    assert main(["validate", str(sc)]) == 2
    err = capsys.readouterr().err
    assert time.perf_counter() - t0 < 60
    assert err.count("\n") == 1 and err.startswith(f"shipsim: error: ship.hull {mesh}: the hull-point visibility"), err
    assert "ray-triangle tests, above the limit 2e+09" in err


@pytest.mark.parametrize("wrapper", [RuntimeError, SystemError])
def test_a_ctrl_c_that_arrives_wrapped_is_an_interruption(monkeypatch, capsys, wrapper):
    """A KeyboardInterrupt that Python (RuntimeError: inside a class body being built) or numba (SystemError:
    while it loads a cached kernel) wraps in another error stops the command with 130, no traceback; the same
    error without a Ctrl-C behind it is not swallowed."""
    from shipsim import cli

    def wrapped(args):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as e:
            raise wrapper("returned a result with an exception set") from e

    monkeypatch.setattr(cli, "cmd_backends", wrapped)
    assert cli.main(["backends"]) == 130
    assert capsys.readouterr().err == "shipsim: interrupted\n"

    def plain(args):
        raise wrapper("a real error")

    monkeypatch.setattr(cli, "cmd_backends", plain)
    with pytest.raises(wrapper, match="a real error"):
        cli.main(["backends"])
