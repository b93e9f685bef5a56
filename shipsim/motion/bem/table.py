"""BEM RAO tables: the CSV writer, the provenance header, the cache, the packaged table of the default ship, and the
entries of ``shipsim rao`` (``python -m shipsim.motion.bem`` is that command). numpy only; a solve goes through
:func:`shipsim.motion.bem.solve.compute_raos` (looked up on that module at call time).
"""

from __future__ import annotations

import datetime
import functools
import hashlib
import json
import math
import os
import re
import tempfile
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np

from ...constants import G, RHO_SEAWATER
from ...ship.meshops import mesh_sha256
from ..rao import DOFS, LCU_1610, MAX_RAO_AMPLITUDE, load_rao_table
from . import solve
from .solve import DRIFT_DAMPING, DRIFT_PERIOD

#: bump when the model or the table layout changes (part of the cache key)
BEM_MODEL_VERSION = "1"
#: packaged table of the default ship, and the speeds it holds [m/s] (0, 5.5 and 11 kn)
DEFAULT_TABLE = Path(__file__).resolve().parents[2] / "data" / "rao" / "lcu1610_bem.csv"
#: packaged table of the box test hull (``ship.hull: box``: the earlier default, solved on its box mesh with the
#: old LCU_1610 particulars, GM 3.0 m)
BOX_TABLE = Path(__file__).resolve().parents[2] / "data" / "rao" / "box_bem.csv"
DEFAULT_SPEEDS = (0.0, 5.5 * 1852 / 3600, 11.0 * 1852 / 3600)


def write_rao_table(path, omega, heading, values, *, speeds=None, header=None):
    """Write an RAO table in shipsim's CSV format (``load_rao_table``), atomically.

    ``omega`` [Nw] rad/s, ``heading`` [Nh] encounter angles [rad]; ``values``: dict DOF -> complex [Nh, Nw], or
    with ``speeds`` [Ns] m/s a list of such dicts (one per speed; a ``speed_m_s`` column is written).
    ``header``: dict written as ``# key: value`` provenance lines; a ``content_sha256`` key in it is written as
    the SHA-256 of the lines after the header (the table; :func:`verified_table` checks it)."""
    path = Path(path)
    omega = np.asarray(omega, float)
    heading = np.asarray(heading, float)
    per_speed = [values] if speeds is None else list(values)
    lines = [f"# {k}: {v}" for k, v in (header or {}).items()]
    cols = ["omega_rad_s", "heading_deg", "dof", "amplitude_si", "phase_deg"]
    if speeds is not None:
        cols = ["speed_m_s"] + cols
    lines.append(",".join(cols))
    for si, vals in enumerate(per_speed):
        for dof in DOFS:
            if dof not in vals:
                continue
            arr = np.asarray(vals[dof], complex)
            amp = np.abs(arr)
            if np.any(amp > MAX_RAO_AMPLITUDE):
                raise ValueError(f"{dof}: RAO amplitude {amp.max():g} exceeds {MAX_RAO_AMPLITUDE:g} m/m or rad/m")
            ph = np.degrees(np.angle(arr))
            for ih, h in enumerate(heading):
                hd = math.degrees(h) % 360.0
                for iw, w in enumerate(omega):
                    row = [f"{w:.6g}", f"{hd:.6g}", dof, f"{amp[ih, iw]:.9e}", f"{ph[ih, iw]:.7f}"]
                    if speeds is not None:
                        row = [f"{speeds[si]:.6g}"] + row
                    lines.append(",".join(row))
    if header and "content_sha256" in header:  # the hash of every line after the provenance header
        nh = len(header)
        digest = hashlib.sha256("\n".join(lines[nh:]).encode()).hexdigest()
        lines = [f"# content_sha256: {digest}" if ln.startswith("# content_sha256:") else ln for ln in lines[:nh]] \
            + lines[nh:]
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=path.name + ".", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as fh:
            fh.write("\n".join(lines) + "\n")
        os.chmod(tmp, 0o644)  # mkstemp makes it private; a table is an ordinary data file
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def cache_dir():
    """The BEM table cache folder: ``bem`` under the cache root (:func:`shipsim.cache.root`:
    $SHIPSIM_CACHE_DIR/bem, else ~/.cache/shipsim/bem, XDG_CACHE_HOME honoured)."""
    from ... import cache

    return cache.root() / "bem"


def _capytaine_version():
    try:
        from importlib.metadata import version

        return version("capytaine")
    except Exception:  # noqa: BLE001
        return "not installed"


def _provenance(mesh_hash, ship, omega, chi, speeds, info, damping_note):
    hy = info["hydro"]
    return {
        "shipsim RAO table": "computed by BEM (shipsim.motion.bem, Capytaine); docs/models.md 'RAOs by BEM'",
        "convention": "docs/conventions.md: chi = 0 head seas, exp(+j omega t), wave crest at the reference point "
                      "(midships, centre line, waterline) at t = 0; roll > 0 starboard down, pitch > 0 bow down",
        "mesh_sha256": mesh_hash,
        "panels": f"{info['panels']} hull (+{info['lid_panels']} lid), max_panel_size {info['max_panel_size_m']:.4g} m,"
                  f" symmetric half solved: {info['symmetric']}",
        "capytaine": info["capytaine"],
        "bem_model_version": BEM_MODEL_VERSION,
        "rho_kg_m3": f"{hy.rho:g}", "g_m_s2": f"{hy.g:g}",
        "ship": ship.name,
        "volume_m3": f"{hy.volume:.6g}", "mass_kg": f"{hy.mass:.6g}",
        "GM_T_m": f"{hy.gm_t:.6g}", "GM_L_m": f"{hy.gm_l:.6g}", "KG_m": f"{hy.kg:.6g}",
        "radii_of_gyration_m": "k_xx %.4g, k_yy %.4g, k_zz %.4g (about G)" % hy.radii_of_gyration,
        "roll_damping": damping_note,
        "roll_natural_period_s": f"{2 * math.pi / info['roll_natural_frequency_rad_s']:.4g}",
        "keeping": f"yaw period {ship.yaw_period:g} s damping {ship.yaw_damping:g}; surge/sway period "
                   f"{DRIFT_PERIOD:g} s damping {DRIFT_DAMPING:g}",
        "forward_speed": "zero-speed BEM coefficients, dynamics at the encounter frequency (no speed terms)",
        "speeds_m_s": " ".join(f"{s:.6g}" for s in speeds),
        "omega_rad_s": " ".join(f"{w:.6g}" for w in omega),
        "heading_deg": " ".join(f"{math.degrees(c):.6g}" for c in chi),
        "solve_time_s": f"{info['bem_solve_s']:.1f}",
        "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
    }


def _cache_key(vertices, faces, ship, omega, hd, speeds, **kw):
    payload = {"mesh": mesh_sha256(vertices, faces), "ship": asdict(ship), "omega": [float(w) for w in omega],
               "headings_deg": [float(h) for h in hd], "speeds": list(speeds), "model": BEM_MODEL_VERSION,
               "capytaine": _capytaine_version(),
               **{k: (None if v is None else np.asarray(v, float).tolist()) if not isinstance(v, (bool, str))
                  else v for k, v in kw.items()}}
    return hashlib.sha256(json.dumps(payload, sort_keys=True, default=str).encode()).hexdigest()


@functools.lru_cache(maxsize=1)
def default_table():
    """The packaged BEM table of the default ship (the LCU 1610 as built at full load,
    :func:`shipsim.ship.model.lcu1610`, with its weight estimate's mass, KG and radii; speeds 0, 5.5 and 11 kn): no
    solve and no Capytaine. Loaded once per process (a :class:`~shipsim.motion.rao.TableRAO` is read-only when
    called)."""
    return load_rao_table(DEFAULT_TABLE)


@functools.lru_cache(maxsize=1)
def box_table():
    """The packaged BEM table of the box test hull (``ship.hull: box``; :data:`BOX_TABLE`)."""
    return load_rao_table(BOX_TABLE)


def _table_path(mesh, particulars, omega, headings_deg, speeds, cache_folder, **kw):
    from ...ship.mesh import read_mesh

    if isinstance(mesh, (str, os.PathLike)):
        vertices, faces = read_mesh(mesh)
    else:
        vertices, faces = mesh
    vertices, faces = np.asarray(vertices, float), np.asarray(faces, np.int64)
    om, hd, sp = solve._grid(omega, headings_deg, speeds)
    key = _cache_key(vertices, faces, particulars, om, hd, sp, **kw)
    folder = Path(cache_folder) if cache_folder is not None else cache_dir()
    return folder / f"bem_{key[:24]}.csv", key, vertices, faces, (om, hd, sp)


def read_provenance(path):
    """The provenance header of a BEM table CSV as a dict of strings (its leading ``# key: value`` lines)."""
    out = {}
    with open(path, encoding="utf-8") as fh:
        for line in fh:
            if not line.startswith("#"):
                break
            key, sep, value = line[1:].partition(":")
            if sep:
                out[key.strip()] = value.strip()
    return out


def table_roll_period(path):
    """The roll natural period [s] a BEM table was solved with (its provenance header)."""
    return float(read_provenance(path)["roll_natural_period_s"])


def verified_table(path, key):
    """Whether the cached table at ``path`` is the one for cache ``key``: its provenance header names ``key`` as its
    ``cache_key`` and its ``content_sha256`` is the SHA-256 of its table lines as read now (a table cut to its first
    speed, with amplitudes zeroed or otherwise changed, or from an older shipsim without the hash, is not)."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError):
        return False
    lines = text.split("\n")
    if lines and lines[-1] == "":
        lines = lines[:-1]
    nh = 0
    while nh < len(lines) and lines[nh].startswith("#"):
        nh += 1
    head = {}
    for ln in lines[:nh]:
        k, sep, v = ln[1:].partition(":")
        if sep:
            head[k.strip()] = v.strip()
    return (head.get("cache_key") == key
            and head.get("content_sha256") == hashlib.sha256("\n".join(lines[nh:]).encode()).hexdigest())


def cache_writable(folder):
    """'' when the cache ``folder`` exists as a writable folder or can be made (its nearest existing ancestor is a
    writable folder), else why not (one phrase)."""
    q = Path(folder)
    while not q.exists() and q != q.parent:
        if q.is_symlink():
            return f"{q} is a broken symbolic link"
        q = q.parent
    if not q.is_dir():
        return f"{q} is a file, not a folder"
    if not os.access(q, os.W_OK | os.X_OK):
        return f"{q} is not writable"
    return ""


#: most panels of a BEM solve after refinement: the dense influence matrices are ~32 N^2 bytes (0.8 GB) and the
#: solve time grows as N^2 (868 panels of the packaged LCU table: 117 s, 11 frequencies x 3 speeds)
MAX_BEM_PANELS = 5000
_PACKAGED_PANELS, _PACKAGED_SOLVE_S = 868, 117.5
#: the default hull's 868-panel solve measured here with the machine otherwise idle [s] (docs/benchmarks.md: 22.3 s
#: of BEM solve; 24-36 s seen with other jobs running): the low end of :func:`expected_solve_s`
_QUIET_SOLVE_S = 22.3


def expected_solve_s(panels):
    """(low, high) [s]: the expected wall time of a BEM solve of ``panels`` panels on the default grid on the
    development machine (2 cores; docs/benchmarks.md), scaled as panels^2 from the default hull's solve idle (low)
    and under load (high). Said before a solve starts; the progress bar's ETA then follows the real rate."""
    r = (float(panels) / _PACKAGED_PANELS) ** 2
    return _QUIET_SOLVE_S * r, _PACKAGED_SOLVE_S * r


def estimate_panels(vertices, faces, max_panel_size=None, omega_max=None, g=G):
    """(panels, panel size h [m], wetted area [m^2]): about how many panels :func:`shipsim.ship.meshops.wetted_hull`
    makes of the hull, from its faces below the waterline without refining them: a face longer than 1.5 h becomes
    about its area over that of an equilateral triangle of edge 0.95 h (the refinement's lattice), any other face
    stays one panel."""
    from ...ship.meshops import DEFAULT_OMEGA_MAX, REFINE_TRIGGER, clip_mesh, panel_size_rule

    h = panel_size_rule(DEFAULT_OMEGA_MAX if omega_max is None else omega_max, g) if max_panel_size is None \
        else float(max_panel_size)
    v, f = clip_mesh(np.asarray(vertices, float), np.asarray(faces, np.int64))
    if len(f) == 0:
        return 0, h, 0.0
    tri = v[f]
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    elen = np.linalg.norm(tri[:, [1, 2, 0]] - tri, axis=2).max(axis=1)
    cell = math.sqrt(3) / 4 * (0.95 * h) ** 2
    big = elen > REFINE_TRIGGER * h
    n = float(np.count_nonzero(~big)) + float(np.sum(np.maximum(1.0, np.ceil(area[big] / cell))))
    return n, h, float(area.sum())


def check_bem_work(vertices, faces, max_panel_size=None, where="ship.hull_mesh"):
    """ValueError (one line starting with ``where``) when the BEM solve of this hull would take more than
    :data:`MAX_BEM_PANELS` panels (:func:`estimate_panels`), with the memory and time it would need; the panel
    count otherwise."""
    n, h, area = estimate_panels(vertices, faces, max_panel_size)
    if n > MAX_BEM_PANELS:
        gb = 32 * n * n / 1e9
        hours = _PACKAGED_SOLVE_S * (n / _PACKAGED_PANELS) ** 2 / 3600
        raise ValueError(f"{where}: the BEM solve would take about {n:.3g} panels (wetted area {area:.4g} m^2 at "
                         f"panel size {h:.3g} m), above the limit {MAX_BEM_PANELS}: about {gb:.3g} GB and "
                         f"{hours:.3g} h; use a coarser mesh, a larger panel size, or a hull of ship size")
    return int(n)


def cached_bem_table(mesh, particulars=LCU_1610, *, omega=None, headings_deg=None, speeds=None,
                     max_panel_size=None, rho=RHO_SEAWATER, g=G, mass=None, gm=None, kg=None, radii=None,
                     roll_damping=None, lid=True, cache_folder=None):
    """The cached table :func:`bem_table` would return for these inputs, or None when the cache misses (no solve,
    no Capytaine needed)."""
    path, key, *_ = _table_path(mesh, particulars, omega, headings_deg, speeds, cache_folder,
                                max_panel_size=max_panel_size, rho=rho, g=g, mass=mass, gm=gm, kg=kg, radii=radii,
                                roll_damping=roll_damping, lid=lid)
    return load_rao_table(path) if path.is_file() and verified_table(path, key) else None


def bem_table(mesh, particulars=LCU_1610, *, omega=None, headings_deg=None, speeds=None, max_panel_size=None,
              rho=RHO_SEAWATER, g=G, mass=None, gm=None, kg=None, radii=None, roll_damping=None, lid=True,
              cache=True, cache_folder=None, n_threads=None, progress=None):
    """A :class:`~shipsim.motion.rao.TableRAO` of a hull by BEM, cached.

    ``mesh``: (vertices, faces) in the body frame or a PLY/OBJ path. The CSV is reused from the cache folder
    (``cache_folder``, default :func:`cache_dir`) when every input (mesh bytes, particulars, grid, options,
    model and Capytaine versions) hashes to the same key; written atomically otherwise. ``progress``: None or
    ``progress(done, total)`` per solved frequency (:func:`shipsim.motion.bem.solve.solve_bem`); not in the key."""
    path, key, vertices, faces, (om, hd, sp) = _table_path(
        mesh, particulars, omega, headings_deg, speeds, cache_folder, max_panel_size=max_panel_size, rho=rho, g=g,
        mass=mass, gm=gm, kg=kg, radii=radii, roll_damping=roll_damping, lid=lid)
    import warnings

    if cache and path.is_file():
        if verified_table(path, key):
            return load_rao_table(path)
        warnings.warn(f"BEM cache: {path} does not verify (its key or content hash differs: cut, changed or "
                      "foreign); solving again and replacing it", RuntimeWarning, stacklevel=2)
    kw = dict(omega=om, headings_deg=hd, speeds=sp, max_panel_size=max_panel_size, rho=rho, g=g, mass=mass, gm=gm,
              kg=kg, radii=radii, roll_damping=roll_damping, lid=lid, n_threads=n_threads, progress=progress,
              extra_header={"cache_key": key, "content_sha256": None})
    why = cache_writable(path.parent) if cache else "caching is off"
    if why:  # checked before the solve, not after it
        if cache:
            warnings.warn(f"BEM cache: {why}; solving without caching (set SHIPSIM_CACHE_DIR to a writable folder)",
                          RuntimeWarning, stacklevel=2)
        with tempfile.TemporaryDirectory(prefix="shipsim_bem_") as d:
            tmp = Path(d) / path.name
            write_bem_table(tmp, vertices, faces, particulars, **kw)
            return load_rao_table(tmp)
    write_bem_table(path, vertices, faces, particulars, **kw)
    return load_rao_table(path)


#: the largest surge, sway or yaw amplitude a BEM table stores [m/m or rad/m] (below the loader's
#: MAX_RAO_AMPLITUDE): where w_e -> 0 in following seas the linear response is set by the assumed keeping springs
#: alone and grows without a hydrodynamic bound (surf-riding, outside linear theory)
KEEPING_CLIP = 0.95 * MAX_RAO_AMPLITUDE


def _clip_keeping_singularity(tables, omega, chi, speeds):
    """Scale surge, sway and yaw entries above KEEPING_CLIP down to it, in place; returns a one-line account
    (empty when nothing was clipped). Only the keeping-model DOFs near w_e = 0 can get there."""
    notes = []
    for table, u in zip(tables, speeds):
        for d in ("surge", "sway", "yaw"):
            v = table[d]
            a = np.abs(v)
            big = a > KEEPING_CLIP
            if big.any():
                ih, iw = np.nonzero(big)
                we = omega[iw] + omega[iw] ** 2 * u * np.cos(chi[ih]) / G
                notes.append(f"{d} at {u:.3g} m/s: {int(big.sum())} entries up to {a.max():.3g} clipped to "
                             f"{KEEPING_CLIP:g} (|w_e| <= {np.abs(we).max():.3g} rad/s)")
                v[big] *= KEEPING_CLIP / a[big]
    return "; ".join(notes)


def write_bem_table(out_path, vertices, faces, particulars=LCU_1610, *, extra_header=None, **kw):
    """Solve and write the CSV table (with a speed column when more than one speed). Returns the info dict."""
    omega, chi, tables, info = solve.compute_raos(vertices, faces, particulars, **kw)
    speeds = (0.0,) if kw.get("speeds") is None else tuple(np.atleast_1d(kw["speeds"]).tolist())
    zeta = info["roll_damping_ratio"]
    note = (f"BEM radiation + equivalent linear viscous damping {info['viscous_roll_damping_N_m_s']:.4g} N m s "
            f"(total {zeta:g} of critical at the roll natural frequency)")
    header = _provenance(mesh_sha256(vertices, faces), particulars, omega, chi, speeds, info, note)
    header.update(extra_header or {})
    clipped = _clip_keeping_singularity(tables, omega, chi, speeds)
    if clipped:
        header["clipped"] = clipped
        import warnings

        warnings.warn(f"BEM RAO table: {clipped}", RuntimeWarning, stacklevel=2)
    if len(speeds) == 1:
        header["speeds_m_s"] += " (the table holds this speed only)"
        write_rao_table(out_path, omega, chi, tables[0], header=header)
    else:
        write_rao_table(out_path, omega, chi, tables, speeds=speeds, header=header)
    return info


def hull_radii(vertices, faces, radii=None):
    """Radii of gyration (k_xx, k_yy, k_zz) [m] about G of a hull mesh: the given ones (``radii``: three values,
    each a number or None), the missing ones from the hull's **own** waterplane, DEFAULT_RADII times its beam, length
    and length (:mod:`shipsim.ship.hydrostatics`), never another ship's."""
    from ...ship.hydrostatics import DEFAULT_RADII
    from ...ship.meshops import clip_mesh

    given = (None, None, None) if radii is None else tuple(radii)
    if len(given) != 3:
        raise ValueError(f"radii: three values (k_xx, k_yy, k_zz) expected, got {radii!r}")
    v, _ = clip_mesh(np.asarray(vertices, float), np.asarray(faces, np.int64))
    wl = v[np.abs(v[:, 2]) < 1e-9 * max(float(-v[:, 2].min()), 1.0)]
    wl = wl if len(wl) else v
    beam, length = float(np.ptp(wl[:, 1])), float(np.ptp(wl[:, 0]))
    own = (DEFAULT_RADII[0] * beam, DEFAULT_RADII[1] * length, DEFAULT_RADII[2] * length)
    return tuple(float(o if g is None else g) for g, o in zip(given, own))


def main_rao(mesh_path, out_path, *, particulars=LCU_1610, omega=None, headings_deg=None, speeds=None,
             max_panel_size=None, mass=None, gm=None, kg=None, radii=None, roll_damping=None, n_threads=None,
             progress=None):
    """CLI entry (``shipsim rao --mesh HULL --out TABLE``): read a PLY/OBJ hull in the body frame, solve, write
    the CSV table. ``mesh_path`` None: the default ship, the LCU 1610 as built at full load
    (:func:`shipsim.ship.model.lcu1610`: its mesh, mass, KG and radii, each unless given; ``gm`` replaces its KG);
    a mesh: its own mass properties, ``mass`` [kg] (default rho V),
    ``kg`` [m] or ``gm`` [m], ``radii`` (k_xx, k_yy, k_zz) [m] about G, any of them None for the hull's own default
    (:func:`hull_radii`). Returns a summary dict (panels, times, roll natural period, the mass properties used,
    output path)."""
    from ...ship.mesh import read_mesh
    from ...ship.model import lcu1610

    if radii is not None and all(r is None for r in radii):
        radii = None
    if mesh_path is None:  # the default ship as built (build_default_table's inputs), a given value replacing its own
        model = lcu1610("full")
        vertices, faces = model.mesh()
        own = model.bem_inputs()
        mass = own["mass"] if mass is None else mass
        radii = own["radii"] if radii is None else radii
        if gm is None and kg is None:
            kg = own["kg"]
    else:
        vertices, faces = read_mesh(mesh_path)
        radii = hull_radii(vertices, faces, radii)
    t0 = time.perf_counter()
    info = write_bem_table(out_path, vertices, faces, particulars, omega=omega, headings_deg=headings_deg,
                           speeds=speeds, max_panel_size=max_panel_size, mass=mass, gm=gm, kg=kg, radii=radii,
                           roll_damping=roll_damping, n_threads=n_threads, progress=progress)
    hy = info["hydro"]
    return {"out": str(out_path), "panels": info["panels"], "lid_panels": info["lid_panels"],
            "bem_solve_s": info["bem_solve_s"], "total_s": time.perf_counter() - t0,
            "roll_natural_period_s": 2 * math.pi / info["roll_natural_frequency_rad_s"],
            "mass_kg": hy.mass, "kg_m": hy.kg, "gm_t_m": hy.gm_t, "radii_m": hy.radii_of_gyration}


def source_checkout():
    """The root folder [Path] of the source checkout this shipsim runs from (a pyproject.toml of project ``shipsim``
    beside the package folder, as in an editable install), or None when it runs from an installed package."""
    root = DEFAULT_TABLE.parents[3]
    try:
        text = (root / "pyproject.toml").read_text(encoding="utf-8")
    except OSError:
        return None
    return root if re.search(r'^name\s*=\s*"shipsim"\s*$', text, re.MULTILINE) else None


def table_destination(out=None):
    """The file [Path] a regenerated RAO table may be written to: ``out``, or (``out`` None) the packaged
    DEFAULT_TABLE, which only a source checkout may rewrite. shipsim never writes into its installed package:
    ValueError (one line, naming --out) for ``out`` None outside a checkout and for an ``out`` inside an installed
    package."""
    pkg = DEFAULT_TABLE.parents[2]
    checkout = source_checkout()
    if out is None:
        if checkout is None:
            raise ValueError(f"--default: give --out (the table CSV to write); shipsim runs from an installed package "
                             f"({pkg}) and never writes into it")
        return DEFAULT_TABLE
    out = Path(out)
    if checkout is None:
        try:
            Path(os.path.abspath(out)).resolve().relative_to(pkg)
        except ValueError:
            return out
        raise ValueError(f"--out {out}: is inside the installed shipsim package ({pkg}); write the table elsewhere "
                         "and give it as ship.rao_table")
    return out


def build_default_table(out_path=None, n_threads=None, progress=None):
    """Solve the default ship's table (the LCU 1610 as built at full load, :func:`shipsim.ship.model.lcu1610`: its
    mesh, its hydrostatic particulars and its weight estimate's mass, KG and radii of gyration; default
    frequencies and headings, speeds 0, 5.5 and 11 kn) into ``out_path``; None: the packaged table, from a source
    checkout only (:func:`table_destination`). Returns a summary as :func:`main_rao`'s."""
    from ...ship.model import lcu1610

    out = table_destination(out_path)
    model = lcu1610("full")
    vertices, faces = model.mesh()
    t0 = time.perf_counter()
    info = write_bem_table(out, vertices, faces, model.particulars(), speeds=DEFAULT_SPEEDS, n_threads=n_threads,
                           progress=progress,
                           extra_header={"hull_model": "shipsim.ship.model.lcu1610('full'), docs/ship-model.md"},
                           **model.bem_inputs())
    return {"out": str(out), "panels": info["panels"], "lid_panels": info["lid_panels"],
            "bem_solve_s": info["bem_solve_s"], "total_s": time.perf_counter() - t0,
            "roll_natural_period_s": 2 * math.pi / info["roll_natural_frequency_rad_s"]}
