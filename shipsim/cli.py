"""Command line: ``shipsim run | validate | plot | config | backends | bench | rao | scene | sweep | sweep-report |
isar | export``.

Bad input prints one line ``shipsim: error: ...`` naming the key or file and the value, and exits with code 2, before
the first pulse; Ctrl-C exits with 130 and leaves no partial output. Each warning is shown once, on one line.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import warnings
from pathlib import Path

from .choices import FIGURE_FORMATS
from .cmdline import check_out as _check_out
from .cmdline import check_space as _check_space
from .cmdline import show_warnings as _show_warnings
from .errors import ConfigError, ShipsimError, caused_by_ctrl_c, human_duration


def _outputs(plan, out):
    from .plotting import figure_files

    files = {"result": out / f"{plan.name}.nc"}
    if plan.products.figures:
        files.update(figure_files(plan.name, out, plan.products.figure_format))
        if plan.isar is not None:  # the ISAR figures (shipsim/isar/plots.py)
            from .isar.plots import figure_names
            from .isar.product import num_windows

            files.update({f"isar_{k}": v for k, v in figure_names(plan.name, out, plan.case_names,
                                                                  num_windows(plan.isar, plan.num_pulses),
                                                                  plan.products.figure_format).items()})
    return files


class _Bar:
    """Progress on stderr (tqdm), fed by the orchestrator's ``progress(done, total, message)``."""

    def __init__(self, label, enabled):
        self.label, self.enabled, self.bar = label, enabled, None

    def __call__(self, done, total, message=""):
        if _CTRL_C_SEEN:  # a Ctrl-C whose KeyboardInterrupt was swallowed (a __del__, an HDF5 callback): stop now
            raise KeyboardInterrupt
        if not self.enabled:
            return
        if self.bar is None:
            from tqdm import tqdm

            self.bar = tqdm(total=total, desc=self.label, unit="pulse", file=sys.stderr, dynamic_ncols=True,
                            leave=True)
        if message:
            self.bar.set_postfix_str(message)
        elif self.bar.postfix:
            self.bar.set_postfix_str("")
        self.bar.update(done - self.bar.n)

    def close(self):
        if self.bar is not None:
            self.bar.close()


class _BemBar:
    """A BEM solve's expected time, said before it starts (:func:`shipsim.motion.bem.expected_solve_s`), then its
    progress per frequency with tqdm's ETA on stderr (a terminal only; the expectation is said always)."""

    def __init__(self, panels, enabled=True, label="BEM solve", stream=None):
        from .motion.bem import expected_solve_s

        lo, hi = expected_solve_s(panels)
        print(f"shipsim: {label}: about {panels} panels; expected {human_duration(lo)} to {human_duration(hi)} on "
              "2 cores (idle to loaded; docs/benchmarks.md)", file=sys.stderr if stream is None else stream, flush=True)
        self.label, self.enabled, self.bar = label, enabled, None

    def __call__(self, done, total):
        if not self.enabled:
            return
        if self.bar is None:
            from tqdm import tqdm

            self.bar = tqdm(total=total, desc=self.label, unit="frequency", file=sys.stderr, dynamic_ncols=True)
        self.bar.update(done - self.bar.n)

    def close(self):
        if self.bar is not None:
            self.bar.close()


def _load(arg):
    from . import config
    from .resources import scenario_path

    return config.load(scenario_path(arg))


def cmd_run(args):
    from . import io
    from .pipeline import build
    from .pipeline.run import run

    cfg = _load(args.scenario)
    out = _check_out(args.out)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        plan = build.plan(cfg, to_file=True)  # every check of the run, before any output folder is made
        files = _outputs(plan, out)
        for f in files.values():  # refuse before any pulse, so nothing is lost or half-done
            io.check_writable(f, args.overwrite)
        _check_space(out, plan.estimates["file_bytes"])
        bar = _Bar(plan.name, not args.quiet and (sys.stderr.isatty() or args.progress))
        if isinstance(plan.rao, build.PendingBEM) and not args.quiet:  # solved before the first pulse: say so
            plan.rao.on_solve = lambda panels: _BemBar(panels, enabled=sys.stderr.isatty(),
                                                    label="BEM solve of the hull's RAOs (cached for later runs)")
        out.mkdir(parents=True, exist_ok=True)
        try:
            # echoes stream into the result file block by block: memory stays bounded for any record length
            with io.ResultWriter(files["result"], overwrite=args.overwrite) as sink:
                res = run(None, progress=bar, plan=plan, sink=sink)
        finally:
            bar.close()
        if plan.products.figures:
            from . import plotting

            with io.ResultView(files["result"]) as ds:  # reads only what the figures draw
                plotting.all_figures(ds, out, overwrite=args.overwrite, spectrum=res.spectrum, rao=res.rao)
            if plan.isar is not None:
                from .isar.plots import run_figures

                run_figures(res, out, overwrite=args.overwrite)
    _show_warnings(caught)
    print(f"shipsim: {plan.name}: {res.info['num_pulses']} pulses x {res.info['num_range_bins']} range bins, "
          f"{res.info['num_scatterers']} scatterers, backend {plan.backend.name}, "
          f"{res.info['timing_s']['total']:.2f} s; reference SNR {res.info['snr_reference_db']:.1f} dB")
    for c in res.cases:
        m = c.metrics
        print(f"  case {c.name:<8} micro-Doppler extent {m['extent_hz']:7.2f} Hz  rms {m['rms_hz']:6.2f} Hz  "
              f"spectrogram -20 dB spread {m['spectrogram_extent_20db_hz']:6.2f} Hz  "
              f"roll std {math.degrees(m['std_roll']):.2f} deg  pitch std {math.degrees(m['std_pitch']):.2f} deg")
    print(f"  {build.stft_summary(plan.stft, plan.radar.prf)}")
    for f in files.values():
        print(f"  wrote {f}")
    return 0


def cmd_validate(args):
    from .pipeline import build

    cfg = _load(args.scenario)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        plan = build.plan(cfg, to_file=True)  # the same checks as a run, before its first pulse
    _show_warnings(caught)
    gib = plan.estimates["memory_bytes"] / 2**30
    print(f"shipsim: {args.scenario}: valid ({plan.name}, backend {plan.backend.name}, {plan.num_pulses} pulses x "
          f"{plan.window.num_bins} range bins, cases {plan.case_names}, about {gib:.2f} GiB)")
    print(f"  {build.stft_summary(plan.stft, plan.radar.prf)}")
    if isinstance(plan.rao, build.PendingBEM):
        from .motion.bem import expected_solve_s

        n = plan.rao.panels()
        lo, hi = expected_solve_s(n)
        print(f"  RAOs: a BEM solve of about {n} panels runs before the first pulse (expected {human_duration(lo)} to "
              f"{human_duration(hi)} on 2 cores; cached for later runs)")
    return 0


def _dpi(text):
    """--dpi: an integer in [50, 1200]."""
    import argparse

    try:
        v = int(text)
    except ValueError:
        v = None
    if v is None or not 50 <= v <= 1200:
        raise argparse.ArgumentTypeError(f"must be an integer in [50, 1200], got {text!r}")
    return v


def cmd_plot(args):
    from . import io, plotting

    path = Path(args.result)
    with io.open_result(path) as ds:
        plotting.check_result(ds, path)  # what the figures need, before anything is drawn
        out = _check_out(args.out or path.parent)
        try:
            files = plotting.all_figures(ds, out, overwrite=args.overwrite, fmt=args.format, dpi=args.dpi)
        except ConfigError as e:  # the sea figure rebuilds the sea and RAOs from the stored scenario
            raise ShipsimError(f"{path}: its resolved scenario does not validate: {e}") from None
    for p in files.values():
        print(f"  wrote {p}")
    return 0


def cmd_config(args):
    from . import config
    from .resources import example_names, example_path

    if args.reference:
        print(config.reference_markdown(), end="")
    elif args.example:
        print(example_path(args.example).read_text(), end="")
    elif args.list:
        print("\n".join(example_names()))
    else:
        import yaml

        print(yaml.safe_dump(config.defaults(), sort_keys=False), end="")
    return 0


def cmd_backends(args):
    """List the propagation backends: name, origin, whether it can run here (its required modules), and what
    it does."""
    from .backends import registry

    rows = registry.describe()
    w = max(len(r["name"]) for r in rows)
    for r in rows:
        state = "available" if r["available"] else f"not available ({r['why']})"
        print(f"{r['name']:<{w}}  {r['origin']}, {state}")
        if r["description"]:
            print(f"{'':<{w}}  {r['description']}")
    return 0


def cmd_bench(args):
    from .studies import bench

    return bench.main(args)


def cmd_results(args):
    opts = (["--out", args.out] if args.out != "docs" else []) + [
        f"--{k.replace('_', '-')}" for k in ("multipath", "no_sionna", "mesh", "clutter", "quick", "overwrite")
        if getattr(args, k)]
    raise ShipsimError("shipsim results: the studies that write docs/results.md are not in the package; from the "
                       f"root of a source checkout run: python -m {' '.join(['studies.results', *opts])}")


def cmd_scene(args):
    from .io import check_writable
    from .rt.scenefile import write_scene

    out = _check_out(args.out)  # a file, or a folder under a file: one line
    for name, v in (("--frequency-hz", args.frequency_hz), ("--temperature-c", args.temperature_c),
                    ("--salinity-psu", args.salinity_psu)):
        if not math.isfinite(v):
            raise ShipsimError(f"{name}: must be finite, got {v!r}")
    targets = [out / "landing_craft.xml", out / "meshes" / "lcu1610.ply", out / "meshes" / "sea.ply"]
    for t in targets:
        check_writable(t, args.overwrite)
    try:
        p = write_scene(out, args.frequency_hz, args.temperature_c, args.salinity_psu, overwrite=args.overwrite)
    except ValueError as e:
        raise ShipsimError(str(e)) from None
    print(f"shipsim: wrote {p} and its meshes")
    return 0


def _float_list(name, text):
    try:
        vals = [float(x) for x in str(text).split(",") if x.strip()]
    except ValueError:
        raise ShipsimError(f"{name}: must be comma-separated numbers, got {text!r}") from None
    if not vals or not all(math.isfinite(v) and v >= 0 for v in vals):
        raise ShipsimError(f"{name}: must be finite numbers >= 0, got {text!r}")
    return vals


def cmd_rao(args):
    import dataclasses
    import importlib.util

    from .io import check_writable
    from .motion import bem
    from .motion.rao import LCU_1610

    if importlib.util.find_spec("capytaine") is None:
        raise ShipsimError("shipsim rao: the BEM solver Capytaine is not installed: pip install 'shipsim[bem]'")
    if args.default and args.mesh:
        raise ShipsimError("--default: regenerates the packaged table of the default hull; give --mesh or --default")
    if args.out is None and not args.default:
        raise ShipsimError("--out: required (the RAO table CSV to write), or --default")
    try:  # never into an installed package; --default without --out: the packaged table, from a checkout only
        out = bem.table_destination(args.out)
    except ValueError as e:
        raise ShipsimError(str(e)) from None
    if out.exists() and out.is_dir():
        raise ShipsimError(f"--out {out}: is a folder; give the CSV file to write")
    _check_out(out.parent)  # its folder: not under a file, writable
    check_writable(out, args.overwrite)
    if args.mesh is not None and not Path(args.mesh).is_file():
        raise ShipsimError(f"--mesh {args.mesh}: file not found")
    over = {}
    for key, name, v in (("gm", "--gm-m", args.gm_m), ("roll_damping", "--roll-damping", args.roll_damping)):
        if v is not None:
            if not math.isfinite(v) or v <= 0:
                raise ShipsimError(f"{name}: must be a number > 0, got {v!r}")
            if v > _RAO_BOUNDS[key]:
                raise ShipsimError(f"{name}: must be <= {_RAO_BOUNDS[key]:g}, got {v!r}")
            over[key] = v
    mp = _rao_mass_properties(args)  # the hull's own mass, KG/GM and radii (a --mesh only)
    for k, (v, where) in mp.items():
        lim = _RAO_BOUNDS.get(k, _RAO_BOUNDS["radius"])
        if v > lim:
            raise ShipsimError(f"{where}: must be <= {lim:g}, got {v!r}")
    mesh_only = [w for v, w in mp.values() if w != "--gm-m"]
    if mesh_only and args.mesh is None:
        raise ShipsimError(f"{mesh_only[0]}: applies to a --mesh hull (the default LCU 1610 hull uses its own "
                           "particulars)")
    if "gm" in mp and "kg" in mp:
        raise ShipsimError(f"{mp['kg'][1]}: give the height of G as KG or as GM ({mp['gm'][1]}), not both")
    if "gm" in mp:
        over["gm"] = mp["gm"][0]
    if args.mesh is None:  # the default ship as built (its packaged table's particulars), not the old box's
        from .ship.model import lcu1610

        base = lcu1610("full").particulars()
    else:
        base = LCU_1610
    try:
        part = dataclasses.replace(base, **over)
    except ValueError as e:
        raise ShipsimError(str(e)) from None
    knots = _float_list("--speeds-kn", args.speeds_kn)
    fast = [k for k in knots if k > _RAO_BOUNDS["speed_kn"]]
    if fast:
        raise ShipsimError(f"--speeds-kn: each speed must be <= {_RAO_BOUNDS['speed_kn']:g} kn (a displacement hull's "
                           f"linear seakeeping), got {fast[0]!r}")
    if args.max_panel_size is not None and not (math.isfinite(args.max_panel_size) and args.max_panel_size > 0):
        raise ShipsimError(f"--max-panel-size: must be a number > 0, got {args.max_panel_size!r}")
    speeds = [k * 1852 / 3600 for k in knots]
    if args.mesh is not None:
        from .ship.mesh import read_mesh

        from .ship.mesh import mesh_counts

        mesh_counts(args.mesh)  # the header's counts first: a 4e9-vertex file is refused unread
        hull = read_mesh(args.mesh)  # a bad file is refused here, before the solve
    else:
        from .ship.model import lcu1610

        hull = lcu1610("full").mesh()
    try:  # the solve's size (panels after refinement, memory, time), before it starts
        panels = bem.check_bem_work(*hull, args.max_panel_size,
                                    where="--max-panel-size" if args.max_panel_size is not None else "--mesh")
    except ValueError as e:
        raise ShipsimError(str(e)) from None
    from .io import atomic_write

    res = {}
    bar = _BemBar(panels, enabled=sys.stderr.isatty(), stream=sys.stdout)  # stdout: stderr keeps one-line errors

    def solve_into(tmp):
        try:
            res.update(bem.main_rao(args.mesh, tmp, particulars=part, speeds=speeds, progress=bar,
                                    max_panel_size=args.max_panel_size, mass=mp.get("mass", (None,))[0],
                                    kg=mp.get("kg", (None,))[0], gm=over.get("gm"),
                                    radii=tuple(mp.get(k, (None,))[0] for k in ("kxx", "kyy", "kzz"))))
        except ValueError as e:
            raise ShipsimError(f"shipsim rao: {e}") from None

    # created without replacing (os.link), as results are: a file that appeared at --out during the solve is
    # kept and the command refused, unless --overwrite
    try:
        atomic_write(out, solve_into, args.overwrite)
    finally:
        bar.close()
    print(f"shipsim: wrote {out}: {res['panels']} panels, BEM {res['bem_solve_s']:.1f} s, roll natural period "
          f"{res['roll_natural_period_s']:.2f} s")
    if args.mesh is not None:
        given = ", ".join(v[1].rsplit(": ", 1)[-1] for v in mp.values()) or "none"
        print(f"shipsim: mass properties: mass {res['mass_kg']:.6g} kg, KG {res['kg_m']:.4g} m, GM_T "
              f"{res['gm_t_m']:.4g} m, radii of gyration k_xx {res['radii_m'][0]:.4g} m, k_yy {res['radii_m'][1]:.4g} m,"
              f" k_zz {res['radii_m'][2]:.4g} m (given: {given}; the others: rho V, the hull's own 0.40 B, 0.25 L, "
              f"0.25 L{'' if ('gm' in mp or 'kg' in mp) else ', and GM ' + format(part.gm, 'g') + ' m assumed'})")
    return 0


#: upper bounds of shipsim rao's numbers: GM [m] (a ship's is metres; 100 m is past any hull), roll damping
#: [fraction of critical], speed [kn] (linear seakeeping of a displacement hull)
_RAO_BOUNDS = {"gm": 100.0, "roll_damping": 10.0, "speed_kn": 60.0, "kg": 100.0, "mass": 1e10, "radius": 1000.0}

#: ``shipsim rao --mass-properties`` YAML keys -> (main_rao argument, the option of the same value)
_MASS_KEYS = {"mass_kg": ("mass", "--mass-kg"), "kg_m": ("kg", "--kg-m"), "gm_m": ("gm", "--gm-m"),
              "kxx_m": ("kxx", "--kxx-m"), "kyy_m": ("kyy", "--kyy-m"), "kzz_m": ("kzz", "--kzz-m")}


def _rao_mass_properties(args):
    """The hull's mass properties of ``shipsim rao``: {argument: (value [SI], where it was given)} from the options
    and ``--mass-properties`` YAML (keys of _MASS_KEYS); each value finite and > 0, none given twice."""
    from .errors import ConfigError
    from .yamlio import read_yaml

    out = {}
    if args.mass_properties is not None:
        path = args.mass_properties
        try:
            doc = read_yaml(path, "mass-properties file")
        except ConfigError as e:
            raise ShipsimError(f"--mass-properties {e}") from None
        if not isinstance(doc, dict):
            raise ShipsimError(f"--mass-properties {path}: must be a mapping of {', '.join(_MASS_KEYS)}")
        for k, v in doc.items():
            if k not in _MASS_KEYS:
                raise ShipsimError(f"--mass-properties {path}: unknown key {k!r} (known: {', '.join(_MASS_KEYS)})")
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
                raise ShipsimError(f"--mass-properties {path}: {k}: must be a number > 0, got {v!r}")
            out[_MASS_KEYS[k][0]] = (float(v), f"{path}: {k}")
    for key, (arg, opt) in _MASS_KEYS.items():
        v = getattr(args, opt[2:].replace("-", "_"))
        if v is None:
            continue
        if not math.isfinite(v) or v <= 0:
            raise ShipsimError(f"{opt}: must be a number > 0, got {v!r}")
        if arg in out:
            raise ShipsimError(f"{opt}: also given as {out[arg][1]}; give it once")
        out[arg] = (float(v), opt)
    return out


def cmd_sweep(args):
    import importlib.util

    from .sweep import engine, spec

    missing = [m for m in ("dask", "distributed", "zarr", "xarray") if importlib.util.find_spec(m) is None]
    if missing:
        raise ShipsimError(f"shipsim sweep: needs {', '.join(missing)}: pip install 'shipsim[sweep]'")
    if args.workers is not None and args.workers < 1:
        raise ShipsimError(f"--workers: must be >= 1, got {args.workers}")
    from .resources import scenario_path

    sw = spec.load(scenario_path(args.sweep))  # a file, or a packaged sweep by name
    out = _check_out(args.out)
    path = Path(args.store) if args.store else out / f"{sw.name}.zarr"
    show = not args.quiet and (sys.stderr.isatty() or args.progress)
    summ = engine.run_sweep(sw, path, executor=args.executor, workers=args.workers, scheduler=args.scheduler,
                            resume=args.resume, overwrite=args.overwrite, allow_large=args.allow_large,
                            progress=show, log=(lambda s: None) if args.quiet else print)
    fails = summ["failed"]
    print(f"shipsim: {sw.name}: {summ['done']}/{summ['members']} members done, {len(fails)} failed this run, "
          f"{summ['wall_s']:.1f} s ({summ['executor']}, {summ['workers'] or 'cluster'} "
          f"worker{'s' if summ['workers'] != 1 else ''}); store {path}")
    for label, over, err in fails:
        print(f"  failed: {label} {over}: {err}")
    return 1 if fails else 0


def cmd_sweep_report(args):
    from .sweep import report

    files = report.main(args)
    for p in files:
        print(f"  wrote {p}")
    return 0


def cmd_ship(args):
    """``shipsim ship [SCENARIO]``: the run's ship as built and loaded (ship.hull), from its own hydrostatics."""
    from . import config
    from .pipeline.build import scenario_hull
    from .resources import scenario_path

    cfg = config.load(scenario_path(args.scenario)) if args.scenario else config.validate({})
    m = scenario_hull(cfg)
    s = m.summary()
    rows = [("ship", s["ship"]), ("hull", f"{s['hull']} (mesh sha256 {s['mesh_sha256'][:16]})")]
    for key, label, unit, fmt in (
            ("loa_m", "length overall", "m", ".2f"), ("lbp_m", "length between perpendiculars", "m", ".2f"),
            ("lwl_m", "waterline length", "m", ".2f"), ("bwl_m", "waterline beam", "m", ".2f"),
            ("depth_m", "depth to the deck", "m", ".2f"), ("volume_m3", "displaced volume", "m^3", ".1f"),
            ("displacement_t", "mass", "t", ".1f"), ("draft_fwd_m", "draft forward", "m", ".3f"),
            ("draft_aft_m", "draft aft", "m", ".3f"), ("draft_mean_m", "mean draft", "m", ".3f"),
            ("trim_m", "trim (by the stern > 0)", "m", ".3f"), ("block_coefficient", "C_B (waterline)", "", ".3f"),
            ("block_coefficient_lbp", "C_B (on L_pp)", "", ".3f"), ("waterplane_area_m2", "waterplane area", "m^2", ".1f"),
            ("lcb_m", "LCB (forward of midships)", "m", ".3f"), ("lcg_m", "LCG", "m", ".3f"),
            ("kb_m", "KB", "m", ".3f"), ("bm_t_m", "BM_T", "m", ".3f"), ("kg_m", "KG", "m", ".3f"),
            ("gm_t_m", "GM_T", "m", ".3f"), ("gm_l_m", "GM_L", "m", ".2f"), ("k_xx_m", "radius of gyration k_xx", "m", ".3f"),
            ("k_yy_m", "radius of gyration k_yy", "m", ".3f"), ("k_zz_m", "radius of gyration k_zz", "m", ".3f"),
            ("height_m", "highest point above the waterline", "m", ".2f")):
        if s.get(key) is not None:
            rows.append((label, f"{s[key]:{fmt}} {unit}".rstrip()))
    if s.get("published_draft_fwd_m") is not None:
        rows.append(("published", f"drafts {s['published_draft_fwd_m']:.3f} m fwd, {s['published_draft_aft_m']:.3f} m "
                                  f"aft, mass {s['published_mass_kg'] / 1000:.1f} t (docs/ship-model.md)"))
    w = max(len(k) for k, _ in rows)
    for k, val in rows:
        print(f"{k:<{w}}  {val}")
    return 0


def build_parser():
    from . import __version__

    p = argparse.ArgumentParser(prog="shipsim", description="Radar micro-Doppler of a ship in a seaway.")
    p.add_argument("--version", action="version", version=f"shipsim {__version__}")
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run a scenario (a YAML file, or the name of a packaged example)")
    r.add_argument("scenario")
    r.add_argument("--out", default="results", help="output folder (default: results)")
    r.add_argument("--overwrite", action="store_true", help="replace existing result files")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.add_argument("--progress", action="store_true", help="progress bar even when stderr is not a terminal")
    r.set_defaults(func=cmd_run)
    sh = sub.add_parser("ship", help="the scenario's ship as built and loaded: volume, drafts, mass, KG, GM, radii, "
                                     "C_B (from the hull's own hydrostatics)")
    sh.add_argument("scenario", nargs="?", help="a scenario file or packaged example (default: the default scenario)")
    sh.set_defaults(func=cmd_ship)
    v = sub.add_parser("validate", help="check a scenario as a run would, without running it")
    v.add_argument("scenario")
    v.set_defaults(func=cmd_validate)
    pl = sub.add_parser("plot", help="redraw the figures of a saved result file")
    pl.add_argument("result")
    pl.add_argument("--out", default=None, help="folder for the figures (default: the result's folder)")
    pl.add_argument("--overwrite", action="store_true", help="replace existing figures")
    pl.add_argument("--format", default=None, choices=FIGURE_FORMATS,
                    help="figure format (default: the result's outputs.figure_format)")
    pl.add_argument("--dpi", default=None, type=_dpi, help="figure resolution [dots per inch], 50-1200 (default: "
                                                           "the result's outputs.figure_dpi)")
    pl.set_defaults(func=cmd_plot)
    c = sub.add_parser("config", help="print the default scenario (YAML), an example, or the key reference")
    g = c.add_mutually_exclusive_group()
    g.add_argument("--defaults", action="store_true", help="every key with its default (the default action)")
    g.add_argument("--reference", action="store_true", help="docs/configuration.md: every key, unit, range")
    g.add_argument("--example", default=None, help="print a packaged example scenario by name")
    g.add_argument("--list", action="store_true", help="list the packaged example scenarios")
    c.set_defaults(func=cmd_config)
    bk = sub.add_parser("backends", help="list the propagation backends (built-in and installed plug-ins) and "
                                         "whether each can run here")
    bk.set_defaults(func=cmd_backends)
    b = sub.add_parser("bench", help="benchmarks (see docs/benchmarks.md)")
    b.add_argument("which", nargs="?", default="all", choices=["all", "motion", "radar", "accuracy", "rt",
                                                               "startup", "po", "sweep", "clutter", "isar"])
    b.add_argument("--out", default=None, help="write the markdown table (and plot) here")
    b.add_argument("--quick", action="store_true", help="smaller sizes (for a smoke test)")
    b.add_argument("--overwrite", action="store_true", help="replace an existing --out file")
    b.set_defaults(func=cmd_bench)
    s = sub.add_parser("results", help="moved: python -m studies.results, from a source checkout (the studies that "
                                       "write docs/results.md are not in the package)")
    s.add_argument("--out", default="docs", help="folder for results.md and figures (default: docs)")
    s.add_argument("--multipath", action="store_true", help="also run the multipath comparison (Sionna RT, ~1 min)")
    s.add_argument("--no-sionna", action="store_true", help="multipath comparison without Sionna (image method only)")
    s.add_argument("--mesh", action="store_true", help="also run the mesh ship (backend: po) against the points "
                                                       "and its RCS polar plot (~3 min)")
    s.add_argument("--clutter", action="store_true", help="also run the sea-clutter study (~1 min)")
    s.add_argument("--quick", action="store_true", help="one seed and short records (a smoke test)")
    s.add_argument("--overwrite", action="store_true", help="replace the existing results and figures")
    s.set_defaults(func=cmd_results)
    ra = sub.add_parser("rao", help="RAO table of a hull mesh by BEM (Capytaine; pip install 'shipsim[bem]')")
    ra.add_argument("--mesh", help="hull mesh PLY/OBJ in the body frame: x forward, y port, z up, metres, calm "
                                   "waterline z = 0 (default: the LCU 1610 hull)")
    ra.add_argument("--out", help="RAO table CSV to write (ship.rao_table format)")
    ra.add_argument("--default", action="store_true",
                    help="the default ship's table (LCU 1610 hull) into --out; without --out, from a source checkout "
                         "only, its packaged table shipsim/data/rao/lcu1610_bem.csv (needs --overwrite)")
    ra.add_argument("--gm-m", type=float, default=None, help="transverse metacentric height (default: the hull's own; the LCU as built: from its weight estimate)")
    ra.add_argument("--mass-kg", type=float, default=None, help="a --mesh hull's mass (default: rho V, free floating)")
    ra.add_argument("--kg-m", type=float, default=None, help="a --mesh hull's height of G above the keel (or --gm-m)")
    for ax, frac in (("xx", "0.40 B"), ("yy", "0.25 L"), ("zz", "0.25 L")):
        ra.add_argument(f"--k{ax}-m", type=float, default=None,
                        help=f"a --mesh hull's radius of gyration k_{ax} about G (default: {frac} of the hull itself)")
    ra.add_argument("--mass-properties", default=None, metavar="FILE.yaml",
                    help="a --mesh hull's mass properties as YAML: mass_kg, kg_m or gm_m, kxx_m, kyy_m, kzz_m")
    ra.add_argument("--roll-damping", type=float, default=None,
                    help="total roll damping ratio at the roll resonance (default: LCU 0.10)")
    ra.add_argument("--speeds-kn", default="0,5.5,11", help="ship speeds of the table (default: 0,5.5,11)")
    ra.add_argument("--max-panel-size", type=float, default=None, help="largest panel [m] (default: lambda_min/6)")
    ra.add_argument("--overwrite", action="store_true", help="replace an existing table")
    ra.set_defaults(func=cmd_rao)
    sc = sub.add_parser("scene", help="write the Mitsuba XML scene (ship hull and sea) for the ray tracer")
    sc.add_argument("--out", default="scenes", help="folder (default: scenes)")
    sc.add_argument("--frequency-hz", type=float, default=3.0e9, help="carrier for the sea-water values in the XML")
    sc.add_argument("--temperature-c", type=float, default=20.0)
    sc.add_argument("--salinity-psu", type=float, default=35.0)
    sc.add_argument("--overwrite", action="store_true", help="replace existing scene files")
    sc.set_defaults(func=cmd_scene)
    sw = sub.add_parser("sweep", help="Monte Carlo sweep of a scenario over a grid of keys and seeds into a Zarr "
                                      "store (docs/sweeps.md; the sweep extra)")
    sw.add_argument("sweep", help="sweep file (YAML), or a packaged sweep by name (sweep_sea_state_heading)")
    sw.add_argument("--out", default="results", help="folder of the store NAME.zarr (default: results)")
    sw.add_argument("--store", default=None, help="the store's path (instead of --out/NAME.zarr)")
    sw.add_argument("--executor", choices=["auto", "serial", "local"], default=None,
                    help="serial, local (a Dask LocalCluster), auto: local when workers > 1 (default: the file's)")
    sw.add_argument("--workers", type=int, default=None, help="worker processes of the local executor")
    sw.add_argument("--scheduler", default=None, help="address of a running Dask scheduler (tcp://host:port)")
    sw.add_argument("--resume", action="store_true", help="continue an interrupted sweep in its store")
    sw.add_argument("--overwrite", action="store_true", help="replace an existing store")
    sw.add_argument("--allow-large", action="store_true", help="run past the file's limits (store size, hours)")
    sw.add_argument("--quiet", action="store_true", help="no progress bar")
    sw.add_argument("--progress", action="store_true", help="progress bar even when stderr is not a terminal")
    sw.set_defaults(func=cmd_sweep)
    sr = sub.add_parser("sweep-report", help="figures of a sweep store, and its data-set export")
    sr.add_argument("store", help="sweep store (NAME.zarr)")
    sr.add_argument("--out", default=None, help="folder for the figures (default: the store's folder)")
    sr.add_argument("--case", default=None, help="case of the heat map and examples (default: the first)")
    sr.add_argument("--export", default=None, help="write the labelled data set here: FILE.npz (numpy) or FILE.nc "
                                                      "(xarray); docs/sweeps.md")
    sr.add_argument("--markdown", default=None, help="write the report section (markdown) here")
    sr.add_argument("--overwrite", action="store_true", help="replace existing figures and files")
    sr.set_defaults(func=cmd_sweep_report)
    from .isar.command import add_parser as _isar_parser  # shipsim isar SCENARIO|RESULT (shipsim/isar/command.py)

    _isar_parser(sub)
    from .export.command import add_parser as _export_parser  # shipsim export RESULT --sigmf (shipsim/export/)

    _export_parser(sub)
    return p


def main(argv=None, _exiting=False):
    """The command line in this process: returns the exit status (0, 2 for bad input, 130 after Ctrl-C).
    Called again in one process (a notebook, a test), each call starts with no Ctrl-C remembered and leaves the
    SIGINT handler as it found it. ``_exiting`` (:func:`entry`): the process ends right after, so a Ctrl-C stays
    ignored once one has been reported."""
    import signal

    global _CTRL_C_SEEN
    _CTRL_C_SEEN = False  # a fresh command (main may be called again in one process)
    main_thread = _in_main_thread()
    before = signal.getsignal(signal.SIGINT) if main_thread else None
    try:
        args = build_parser().parse_args(argv)  # a Ctrl-C during the parser's imports is an interruption too
        return args.func(args)
    except ShipsimError as e:
        print(f"shipsim: error: {' '.join(str(e).split())}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return _interrupted()
    except Exception as e:  # noqa: BLE001 - a Ctrl-C can arrive wrapped: re-raised unless it is one
        if caused_by_ctrl_c(e):
            return _interrupted()
        raise
    finally:
        if main_thread and not _exiting and before is not None:
            signal.signal(signal.SIGINT, before)


def _in_main_thread():
    """Whether this is the main thread (the only one where a SIGINT handler may be set)."""
    import threading

    return threading.current_thread() is threading.main_thread()


def _interrupted():
    """Report Ctrl-C and ignore any further one until :func:`main` returns, so that the exit status stays 130
    while the command (and, under :func:`entry`, the process) ends."""
    import signal

    global _CTRL_C_SEEN
    if _in_main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    print("shipsim: interrupted", file=sys.stderr)
    _CTRL_C_SEEN = True
    return 130


#: the command was stopped by Ctrl-C: set by the command's Ctrl-C handler (:func:`entry`) and by
#: :func:`_interrupted`, cleared when :func:`main` starts. Checked between the run's blocks (the progress
#: callback), so a KeyboardInterrupt that Python reported as ignored (raised inside a __del__ or a weakref
#: callback) or that HDF5 swallowed in one of its callbacks still stops the run at the next block; read by
#: :func:`entry` for the exit status
_CTRL_C_SEEN = False


def _on_ctrl_c(signum, frame):
    global _CTRL_C_SEEN
    _CTRL_C_SEEN = True
    raise KeyboardInterrupt


def entry():
    """The ``shipsim`` command (console script, ``python -m shipsim``): :func:`main`, then the process's exit.
    Ctrl-C raises KeyboardInterrupt as Python's own handler does, and is also remembered (:data:`_CTRL_C_SEEN`).
    After a Ctrl-C that stopped the command (status 130) it has already removed what it was writing, and the
    process ends at once once its output is flushed: an interpreter finalizing after a start-up cut short inside
    numba's or HDF5's initialisation sometimes crashed (status -11) or re-raised the signal (-2) instead of
    exiting 130. (A Ctrl-C lost after the run's last block, inside a callback, does not stop a command that then
    finishes: it exits 0 with its files complete.)"""
    import signal

    signal.signal(signal.SIGINT, _on_ctrl_c)
    try:
        code = main(_exiting=True)
    except BaseException:  # an error out of an initialisation that a Ctrl-C cut short is that Ctrl-C
        if not _CTRL_C_SEEN:
            raise
        code = _interrupted()
    if code == 130 and _CTRL_C_SEEN:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(130)
    sys.exit(code)


if __name__ == "__main__":
    entry()
