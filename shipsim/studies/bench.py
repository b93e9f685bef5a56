"""``shipsim bench``: speed benchmarks (never timed tests). Ratios are measured within one run.

* motion   -- 4 DOFs x 200 components x 1e6 samples: component-samples per second, next to one numpy cos over an
              array of the same size (200 x 1e6), in the same process.
* radar    -- direct compressed synthesis in scatterer-pulses per second (100 scatterers x 5000 pulses), and the
              end-to-end paper scenario (configs/paper_sea_state_4.yaml, all three cases).
* rt       -- Sionna RT every-pulse tracing of the 100-point landing craft over a flat sea (ms per pulse,
              kernels compiled after warm-up).
* accuracy -- run time against error of the ray-traced and analytic methods (docs/benchmarks.md).
* po       -- the physical-optics backend on the mesh ship (ms/pulse, facets, rays), the paper case end to end
              against free space, the re-cast error against casting every pulse, and the wideband table (run time
              against error of the facet responses at 100 MHz, 300 MHz and 1 GHz, bench_po_wideband).
* isar     -- time per ISAR image (512 pulses x 256 range cells), each stage timed (bench_isar).
* startup  -- whole-process wall time of ``shipsim run paper_sea_state_4`` (NetCDF only, and NetCDF + figures)
              next to a bare ``python -c "import numpy"``, each a fresh process, interleaved, 10 rounds (2 with
              --quick) after a warm-up of each: best, median, worst, the ratio to numpy against the 25x goal,
              and the load average.
"""

from __future__ import annotations

import math
import platform
import time
from pathlib import Path

import numpy as np

from shipsim.errors import human_duration
from shipsim.resources import example_path
from shipsim.studies.progress import steps

#: about how long each benchmark takes on the development machine (2 cores, idle) [s], (full, --quick), from the
#: runs in docs/benchmarks.md; said before a benchmark starts (under load expect up to 3x), the progress bars'
#: ETA then follows the real rate
EXPECTED_S = {"motion": (10, 5), "radar": (20, 10), "rt": (120, 40), "po": (450, 200), "startup": (160, 45),
              "isar": (10, 8), "sweep": (360, 90), "accuracy": (660, 60), "clutter": (60, 20)}
#: the benchmarks ``shipsim bench all`` runs (sweep is not in it: it runs the whole example sweep twice)
ALL = ("motion", "radar", "rt", "po", "startup", "isar", "accuracy", "clutter")


def expected_s(which, quick=False):
    """About how long ``shipsim bench WHICH`` takes here [s] (:data:`EXPECTED_S`; ``all``: the sum)."""
    names = ALL if which == "all" else (which,)
    return float(sum(EXPECTED_S[n][1 if quick else 0] for n in names))


def _best(fn, repeat=3):
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def bench_motion(quick=False):
    from shipsim.motion.rao import LCU_1610, ClosedFormRAO
    from shipsim.motion.synthesis import synthesize_motion
    from shipsim.sea.spectra import make_spectrum

    n_t = 100_000 if quick else 1_000_000
    m = synthesize_motion(make_spectrum("ittc", 1.88), ClosedFormRAO(LCU_1610), 2.5, math.radians(45),
                          dofs=("heave", "roll", "pitch", "yaw"), num_frequencies=200, seed=1)
    t = np.arange(n_t) / 500.0
    m.synthesize(t[:1000])
    ts = _best(lambda: m.synthesize(t), 2)
    x = np.random.default_rng(0).random(m.num_components * n_t)
    tc = _best(lambda: np.cos(x), 2)
    del x
    cs = 4 * m.num_components * n_t
    return [("motion synthesis (disp. + rate + accel.)", f"4 DOF x {m.num_components} comp. x {n_t:.0e} samples",
             ts, f"{cs / ts:.3g} component-samples/s"),
            ("numpy cos, same array size", f"{m.num_components} x {n_t:.0e}", tc,
             f"synthesis / cos time = {ts / tc:.2f}")]


def bench_radar(quick=False):
    from shipsim import config, scenario
    from shipsim.constants import C0
    from shipsim.radar.echo import synthesize_compressed
    from shipsim.radar.radar import Radar

    radar = Radar()
    P, N = (1000 if quick else 5000), 100
    rng = np.random.default_rng(0)
    L = 2 * (5000 + rng.uniform(-25, 25, (P, N)))
    amp = np.ones((P, N), complex)
    nb = int(70 * 2 / C0 * radar.fs)
    tau0 = 2 * 4965 / C0
    import numba

    synthesize_compressed(L[:10], amp[:10], radar.wavelength, radar.fs, tau0, radar.pulse, nb)
    nthreads = numba.get_num_threads()
    rows = []
    for th in sorted({1, nthreads}):
        numba.set_num_threads(th)
        t1 = _best(lambda: synthesize_compressed(L, amp, radar.wavelength, radar.fs, tau0, radar.pulse, nb), 5)
        rows.append((f"direct compressed synthesis, {th} thread{'s' if th > 1 else ''}",
                     f"{N} scatterers x {P} pulses, {2 * radar.pulse.response_table[1] + 1} bins each", t1,
                     f"{P * N / t1:.3g} scatterer-pulses/s"))
    numba.set_num_threads(nthreads)
    cfg = config.load(example_path("paper_sea_state_4"))
    if quick:
        cfg = cfg.override(duration_s=2.0)
    scenario.run(cfg)  # warm (numba cache, tables)
    res = {}

    def go():
        res["r"] = scenario.run(cfg)
    te = _best(go, 3)
    r = res["r"]
    ti = r.info["timing_s"]
    rows.append(("end-to-end paper scenario (3 cases)", f"{r.info['num_pulses']} pulses x {len(r.cases)} cases x "
                 f"{r.info['num_scatterers']} scatterers", te,
                 f"{te / len(r.cases):.3f} s per case; paths {ti['paths']:.2f} s, echo+noise {ti['echo']:.2f} s"))
    return rows


def bench_rt(quick=False):
    from shipsim.rt.llvm import init_mitsuba

    init_mitsuba()  # before drjit is imported: it selects the libLLVM
    from shipsim import config
    from shipsim.backends.base import PoseBlock
    from shipsim.backends.image_method import ImageMethodBackend
    from shipsim.backends.sionna import SionnaBackend
    from shipsim.pipeline.build import plan
    from shipsim.ship.kinematics import rotation_matrices

    import drjit as dr

    rows = []
    for mode in ("analytic", "traced"):
        cfg = config.validate({"backend": "sionna", "sea": {"reflect": True},
                               "sionna": {"sea_paths": mode, "retrace": "every"}})
        pl = plan(cfg)
        scat = pl.scatterers
        be = SionnaBackend(pl.backend.context)
        n = 20 if quick else 100
        t = np.arange(n) / 500.0
        roll = np.radians(3) * np.sin(2 * np.pi * t / 4)
        pitch = np.radians(2) * np.sin(2 * np.pi * t / 6)
        R = rotation_matrices(roll, pitch, np.full(n, math.radians(45)))
        ref = np.stack([5000 + 1.8 * t, 1.8 * t, 0.2 * np.sin(t)], 1)
        pos = ref[:, None, :] + np.einsum("tij,nj->tni", R, scat.positions)
        vel = np.zeros_like(pos)
        be.paths(PoseBlock(t[:3], pos[:3], vel[:3], ref[:3], np.zeros_like(ref[:3]), R[:3]))  # warm-up compiles
        dr.set_flag(dr.JitFlag.KernelHistory, True)
        dr.kernel_history()
        t0 = time.perf_counter()
        pt = be.paths(PoseBlock(t, pos, vel, ref, np.zeros_like(ref), R))
        el = time.perf_counter() - t0
        hist = dr.kernel_history()
        dr.set_flag(dr.JitFlag.KernelHistory, False)
        misses = sum(1 for h in hist if h.get("type") == dr.KernelType.JIT and not h.get("cache_hit", True))
        npaths = int(np.count_nonzero(pt.gain[0]))
        st = be.stats
        rows.append((f"Sionna RT every-pulse tracing, sea paths {mode}",
                     f"{len(scat)} points, flat sea, max_depth {be._state.max_depth}, {npaths} paths/pulse, "
                     f"{n} pulses, {be._state.samples_per_sp} samples/point", el,
                     f"{1e3 * el / n:.1f} ms/pulse (solve {1e3 * st['solve_s'] / st['solves']:.1f} ms); {misses} "
                     "kernels compiled after warm-up"))
    im = ImageMethodBackend(pl.backend.context)
    t1 = time.perf_counter()
    im.paths(PoseBlock(t, pos, vel, ref, np.zeros_like(ref), R))
    el_im = time.perf_counter() - t1
    return rows + [("analytic image method", f"same {n} pulses", el_im, f"{1e3 * el_im / n:.3f} ms/pulse")]


#: the re-cast settings of the run-time-against-error table (po.recast_deg [deg]; 0: every pulse, the reference)
RECAST_TABLE_DEG = (0.005, 0.01, 0.02, 0.05, 0.1)
#: the issue's goals for one case of the paper mesh case end to end: ms/pulse, peak memory [bytes], measured/limit
PO_GOAL_MS = 2.0
PO_GOAL_BYTES = 500 * 2**20
PO_GOAL_RATIO = 3.0


def bench_po(quick=False):
    """The po backend: one case of the paper mesh case end to end in a fresh process (ms/pulse: paths -- kernel,
    casts, the rest -- and echo; peak memory), the limit model (shipsim.studies.po_limit) and the ratio
    measured/limit, the paper case's three cases against free space, and the re-cast schedule's run time against
    its error (every setting of :data:`RECAST_TABLE_DEG` against casting every pulse)."""
    from shipsim import config, scenario
    from shipsim.pipeline.build import build_backend, plan
    from shipsim.studies import po_limit

    dur = 2.0 if quick else 10.0
    res = po_limit.run_child(dur)
    n, tm, st = res["pulses"], res["timings"], res["stats"]
    el = res["wall_s"]
    ms = 1e3 * el / n
    lit, rays = st.get("lit", 0) / n, st["rays"] / n
    other = tm["paths"] - st["kernel_s"] - st["cast_s"]
    rows = [("po backend: paths of the default hull", f"{res['facets']} facets (max edge {res['max_edge_m']:.2f} m), "
             f"4 paths each, {n} pulses", tm["paths"],
             f"{1e3 * tm['paths'] / n:.2f} ms/pulse (kernel {1e3 * st['kernel_s'] / n:.2f}, casts "
             f"{1e3 * st['cast_s'] / n:.2f}, the rest {1e3 * other / n:.2f}); {st['casts']} casts, "
             f"{rays:.0f} rays/pulse ({st['rays'] / max(st['cast_s'], 1e-9) / 1e6:.1f} M rays/s with their set-up); "
             f"{st['columns'] / max(1, -(-n // 1000)):.0f} path columns per block, {lit:.0f} lit facet-paths/pulse"),
            ("po: one case end to end (paths + echo), fresh process", f"{n} pulses", el,
             f"{ms:.2f} ms/pulse (echo {1e3 * tm['echo'] / n:.2f}); goal {PO_GOAL_MS:g} ms/pulse "
             f"{'met' if ms <= PO_GOAL_MS else 'not met'}; peak memory {res['maxrss_bytes'] / 2**20:.0f} MB (goal "
             f"{PO_GOAL_BYTES / 2**20:.0f} MB {'met' if res['maxrss_bytes'] < PO_GOAL_BYTES else 'not met'}; the "
             f"plan's estimate {res['memory_bytes_estimate'] / 2**20:.0f} MB, of it the backend's "
             f"{res['paths_bytes_estimate'] / 2**20:.0f} MB)")]
    # the limit model, its rates measured here now
    cfg = config.load(example_path("paper_sea_state_4_mesh"))
    one = cfg.override(duration_s=0.1, cases=[{"name": "all", "dofs": ["heave", "roll", "pitch", "yaw"]}])
    p = plan(one)
    be = build_backend(p)
    t0 = time.perf_counter()
    r = po_limit.rates(be)
    tr = time.perf_counter() - t0
    _, m_half, os_ = p.radar.pulse.response_table
    floor, parts = po_limit.floor_ms(r, rays, lit, po_limit.extent_bins(be, p.radar.bin_spacing), os_,
                                     2 * m_half + 1)
    ratio = ms / floor
    rows.append(("po: limit model (2 threads)", "per pulse: rays + 1 triangle integral per lit facet-path + echo "
                 "(1 phasor, 2 MACs a path, 2M+1 MACs an occupied cell)", tr,
                 f"floor {floor:.2f} ms/pulse = rays {parts['rays']:.2f} ({r['rays_per_s'] / 1e6:.1f} M rays/s in one "
                 f"ray_test call) + kernel {parts['kernel']:.2f} ({r['integrals_per_s'] / 1e6:.1f} M integrals/s) + "
                 f"echo {parts['echo']:.2f} ({r['phasors_per_s'] / 1e6:.0f} M phasors/s, {r['macs_per_s'] / 1e9:.2f} G "
                 f"complex MACs/s); measured/limit {ratio:.1f} (goal {PO_GOAL_RATIO:g}: "
                 f"{'met' if ratio <= PO_GOAL_RATIO else 'not met'})"))
    res_ = {}
    fs_cfg = config.load(example_path("paper_sea_state_4"))
    pcfg = cfg
    if quick:
        pcfg, fs_cfg = cfg.override(duration_s=1.0), fs_cfg.override(duration_s=1.0)

    def go(c, key):
        res_[key] = scenario.run(c)
    tf = _best(lambda: go(fs_cfg, "fs"), 1 if quick else 2)
    t0 = time.perf_counter()
    go(pcfg, "po")
    tp = time.perf_counter() - t0
    ncase = len(res_["po"].cases)
    rows += [("paper case, free space (3 cases)", f"{res_['fs'].info['num_pulses']} pulses x {ncase} cases", tf,
              f"{tf / ncase:.3f} s per case"),
             ("paper case, mesh ship by PO (3 cases)", f"{res_['po'].info['num_pulses']} pulses x {ncase} cases, "
              "sea paths on", tp, f"{tp / ncase:.2f} s per case, {tp / tf:.0f}x free space")]
    # the re-cast schedule: run time against error, every setting against casting every pulse (same sea, pulses)
    short = one.override(duration_s=1.0 if quick else 2.0, radar={"noise": False})
    t0 = time.perf_counter()
    ref = scenario.run(short.override(po={"recast_deg": 0.0}))
    te = time.perf_counter() - t0
    rows.append(("po: cast every pulse (reference)", f"{ref.info['num_pulses']} pulses, 1 case", te, "-"))
    e0, s0 = ref.cases[0].echo, ref.cases[0].spectrogram.power
    for deg in RECAST_TABLE_DEG:
        t0 = time.perf_counter()
        got = scenario.run(short.override(po={"recast_deg": deg}))
        td = time.perf_counter() - t0
        e1, s1 = got.cases[0].echo, got.cases[0].spectrogram.power
        err = 10 * math.log10(max(float(np.sum(np.abs(e1 - e0) ** 2) / np.sum(np.abs(e0) ** 2)), 1e-30))
        serr = 10 * math.log10(max(float(np.sum(np.abs(s1 - s0)) / np.sum(np.abs(s0))), 1e-30))
        mark = " (default)" if deg == config.Po().recast_deg else ""
        rows.append((f"po: re-cast at {deg:g} deg{mark}", "same", td,
                     f"{te / td:.2f}x faster; echo error {err:.1f} dB, spectrogram error {serr:.1f} dB (vs every "
                     "pulse)"))
    return rows


#: the wideband table's hull part: the default hull's 0.75 m facets of its side that faces the radar, whose
#: centroids lie within this distance of midship (x_B) and whose vertices are all this high above the calm sea
#: (clear of the waterline in the paper case's heave and roll; the midship side is flat: no self-shadowing), written
#: as a mesh of their own, so that every method sees the same lit surface (docs/benchmarks.md)
WIDEBAND_HALF_LENGTH_M = 2.0
WIDEBAND_MIN_Z_M = 0.8
#: the wideband table's reference: every facet of the part cut to this edge [m], one path at its centroid
WIDEBAND_REFERENCE_EDGE_M = 0.01


def bench_po_wideband(quick=False):
    """Run time against error of the po backend's facet responses at 100 MHz, 300 MHz and 1 GHz (issue 22 part 3):
    the centroid rule (facets <= c / (4B)) and range strips (0.75 m facets; strip_cells 0.5, 0.25, 0.125) against
    the finely subdivided reference (facets of :data:`WIDEBAND_REFERENCE_EDGE_M`, each one path at its centroid),
    on a part of the default hull (its side facing the radar, 2 x :data:`WIDEBAND_HALF_LENGTH_M` long at midship,
    from :data:`WIDEBAND_MIN_Z_M` up to the deck: the full hull's 1 cm reference would be ~10^7 facets, and this
    part has no shadow or waterline edge that the facet sizes would resolve differently), direct paths only, the paper
    case's motion, 50 pulses (20 with --quick). Error: the compressed echo's energy of difference over the
    reference's [dB]; time: the backend's paths plus the echo synthesis [ms/pulse]."""
    import dataclasses
    import tempfile

    from shipsim import config
    from shipsim.backends.po import MAX_PO_FACETS, PoBackend, hull_mesh_path, load_hull
    from shipsim.config import Po
    from shipsim.em.po import default_max_edge, facets, subdivide, subdivided_count
    from shipsim.pipeline.build import build_motion, plan
    from shipsim.pipeline.plan import streams
    from shipsim.pipeline.simulate import simulate
    from shipsim.ship.mesh import write_ply

    base = config.load(example_path("paper_sea_state_4_mesh"))
    base = base.override(duration_s=0.04 if quick else 0.1, cases=[{"name": "all",
                                                                    "dofs": ["heave", "roll", "pitch", "yaw"]}])
    rows = []
    with tempfile.TemporaryDirectory(prefix="shipsim-wideband-") as tmp:
        p0 = plan(base)
        v, f, _ = load_hull(hull_mesh_path(p0.backend.context))
        tri, _ = subdivide(v, f, 0.75)
        c, nrm, _, _ = facets(tri.reshape(-1, 3), np.arange(3 * len(tri)).reshape(-1, 3))
        # the side facing the radar (body frame, the ship on its course), clear of the sea and of self-shadowing
        tr = p0.track
        u = np.asarray(p0.backend.context.radar.position, float) - np.asarray(tr.p0, float)
        dB = np.array([u[0] * math.cos(tr.course) + u[1] * math.sin(tr.course),
                       -u[0] * math.sin(tr.course) + u[1] * math.cos(tr.course), u[2]]) / np.linalg.norm(u)
        keep = ((np.abs(c[:, 0]) <= WIDEBAND_HALF_LENGTH_M) & (tri[:, :, 2].min(axis=1) >= WIDEBAND_MIN_Z_M)
                & (nrm @ dB > 0.1))
        part = tri[keep]
        mesh = str(Path(tmp) / "hull_part.ply")
        write_ply(mesh, part.reshape(-1, 3), np.arange(3 * len(part)).reshape(-1, 3))
        import warnings

        for B in (100e6, 300e6, 1e9):
            cfg = base.override(radar={"bandwidth_hz": B, "sampling_rate_hz": 1.2 * B, "noise": False},
                                po={"sea_paths": False})
            p = plan(cfg)
            model = build_motion(p)

            def run(**opts):
                ctx = dataclasses.replace(p.backend.context, hull_mesh=mesh,
                                          options=Po(**{**p.backend.context.options.model_dump(), **opts}))
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")  # the part is an open mesh (a notice)
                    be = PoBackend(ctx)
                    tm = {}
                    echo = np.concatenate([b.echo for b in simulate(p, model, be, streams(p.seed), timings=tm)
                                           if hasattr(b, "echo")])
                return echo, tm["paths"] + tm["echo"], be

            run(facet_response="range_strips")  # warm: numba's kernels
            ref, tref, bref = run(facet_response="centroid", max_facet_m=WIDEBAND_REFERENCE_EDGE_M)
            n = ref.shape[0]
            e2 = float(np.sum(np.abs(ref) ** 2))

            def row(name, echo, t, be, paths):
                err = 10 * math.log10(max(float(np.sum(np.abs(echo - ref) ** 2)) / e2, 1e-30))
                rows.append((f"po wideband {B / 1e6:g} MHz: {name}", f"{be.num_facets} facets, {paths} paths/pulse, "
                             f"{n} pulses", t, f"{1e3 * t / n:.2f} ms/pulse, error {err:.1f} dB"))

            row(f"reference (centroid, {WIDEBAND_REFERENCE_EDGE_M:g} m facets)", ref, tref, bref,
                bref.stats["columns"] // max(1, -(-n // 1000)))
            echo, t, be = run(facet_response="centroid")
            row(f"centroid rule (facets <= c/(4B) = {be.max_edge:.3g} m)", echo, t, be,
                be.stats["columns"] // max(1, -(-n // 1000)))
            for sc in (0.5, 0.25, 0.125):
                echo, t, be = run(facet_response="range_strips", strip_cells=sc)
                row(f"range strips, strip_cells {sc:g}{' (default)' if sc == Po().strip_cells else ''}", echo, t,
                    be, be.stats["nodes"] // max(1, -(-n // 1000)))
            # the whole default hull with the sea paths, po's defaults (facet_response auto)
            full = plan(cfg.override(po={"sea_paths": True}))
            be = full.backend.build()
            tm = {}
            for _ in simulate(full, build_motion(full), be, streams(full.seed), timings=tm):
                pass
            t = tm["paths"] + tm["echo"]
            cols = be.stats.get("nodes", be.stats["columns"]) // max(1, -(-n // 1000))
            nrule = subdivided_count(v, f, default_max_edge(B), MAX_PO_FACETS)
            rows.append((f"po wideband {B / 1e6:g} MHz: whole hull, defaults ({be.facet_mode})",
                         f"{be.num_facets} facets, 4 kinds, {cols} paths/pulse, {n} pulses", t,
                         f"{1e3 * t / n:.2f} ms/pulse (paths {1e3 * tm['paths'] / n:.2f}, echo "
                         f"{1e3 * tm['echo'] / n:.2f}); the centroid rule: "
                         f"{'> ' if nrule > MAX_PO_FACETS else ''}{min(nrule, MAX_PO_FACETS)} facets"))
    return rows


#: the start-up goal (issue 18): the paper run within this many times a bare ``python -c "import numpy"``
STARTUP_GOAL_RATIO = 25.0


def bench_startup(quick=False):
    """Whole-process wall time of the paper run (configs/paper_sea_state_4.yaml: 3 cases x 5000 pulses, NetCDF
    only, and NetCDF + 3 PNG figures) next to a bare ``python -c "import numpy"``, each a fresh process, side by
    side in one run: one warm-up of each command (numba's kernel cache, the response-table cache, Python's bytecode
    cache, the OS file cache), then 10 rounds (2 with ``quick``) of the three commands interleaved, so a burst of load elsewhere hits
    every command alike. Reports best, median and worst [s] of each, the ratio of each run's best and median to
    the numpy baseline's against :data:`STARTUP_GOAL_RATIO`, and the load average before and after."""
    import os
    import sys
    import tempfile

    import yaml

    import shipsim

    repeat = 2 if quick else 10
    # the child processes import this shipsim, whatever is installed
    root = str(Path(shipsim.__file__).resolve().parents[1])
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([root] + [q for q in [os.environ.get("PYTHONPATH")] if q]))
    # as a user's Python runs: it caches the modules' bytecode (a shell with PYTHONDONTWRITEBYTECODE set would
    # make every run compile shipsim's ~100 modules from source again, about 0.2-0.3 s that no user pays)
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    load0 = os.getloadavg()
    with tempfile.TemporaryDirectory(prefix="shipsim-bench-") as tmp:
        tmp = Path(tmp)
        d = yaml.safe_load(example_path("paper_sea_state_4").read_text())
        d.setdefault("outputs", {})["figures"] = False
        nofig = tmp / "paper_nofig.yaml"
        nofig.write_text(yaml.safe_dump(d, sort_keys=False))
        run = [sys.executable, "-m", "shipsim.cli", "run"]
        cmds = {"numpy": [sys.executable, "-c", "import numpy"],
                "nofig": run + [str(nofig), "--out", str(tmp / "a"), "--overwrite", "--quiet"],
                "full": run + [str(example_path("paper_sea_state_4")), "--out", str(tmp / "b"), "--overwrite",
                               "--quiet"]}
        bar = steps((repeat + 1) * len(cmds), "bench startup (fresh processes)")
        try:
            for c in cmds.values():  # warm-up
                _run_child(c, env)
                bar.update()
            times = {k: [] for k in cmds}
            for _ in range(repeat):
                for k, c in cmds.items():
                    t0 = time.perf_counter()
                    _run_child(c, env)
                    times[k].append(time.perf_counter() - t0)
                    bar.update()
        finally:
            bar.close()
    load1 = os.getloadavg()
    best = {k: min(v) for k, v in times.items()}
    med = {k: float(np.median(v)) for k, v in times.items()}
    worst = {k: max(v) for k, v in times.items()}
    load = f"load average {load0[0]:.2f} before, {load1[0]:.2f} after, {os.cpu_count()} cores"

    def spread(k):
        return f"best {best[k]:.2f} s, median {med[k]:.2f} s, worst {worst[k]:.2f} s of {repeat}"

    def ratio(k):
        rb, rm = best[k] / best["numpy"], med[k] / med["numpy"]
        goal = "met" if rb <= STARTUP_GOAL_RATIO else "not met"
        return (f"{rb:.1f}x numpy (best/best), {rm:.1f}x (median/median); goal <= {STARTUP_GOAL_RATIO:g}x: {goal}"
                f" by the best run, {'met' if rm <= STARTUP_GOAL_RATIO else 'not met'} by the median")

    return [("python -c 'import numpy' (baseline)", "fresh process", best["numpy"], f"{spread('numpy')}; {load}"),
            ("shipsim run paper_sea_state_4, NetCDF only", "3 cases x 5000 pulses, fresh process", best["nofig"],
             f"{spread('nofig')}; {ratio('nofig')}"),
            ("shipsim run paper_sea_state_4, NetCDF + 3 figures", "same", best["full"],
             f"{spread('full')}; {ratio('full')}")]


def _run_child(cmd, env):
    """Run one timed child process; a failure says which command and its last stderr lines (not only 'exit 1')."""
    import subprocess

    r = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if r.returncode != 0:
        raise RuntimeError(f"bench: {' '.join(cmd[1:])} failed (exit {r.returncode}): {r.stderr.strip()[-1500:]}")


def bench_sweep(quick=False):
    """The example sweep (configs/sweep_sea_state_heading.yaml; --quick: sea states 2, 4, 6 x headings 0, 90, 180 x 2
    seeds) serially and on a 2-worker LocalCluster (cluster start included), in the same process; per-member
    overhead = serial wall time per member - the median plain ``scenario.run`` of a member; store size on disk."""
    import os
    import shutil
    import tempfile

    from shipsim import scenario
    from shipsim.sweep import engine, spec

    import yaml

    src = example_path("sweep_sea_state_heading")
    d = yaml.safe_load(src.read_text())
    if quick:
        d.update(grid={"sea.sea_state": [2, 4, 6], "sea.heading_deg": [0, 90, 180]}, seeds=2)
    sw = spec.validate(d, source=src)
    n = sw.num_members
    load0 = os.getloadavg()
    walls, size = {}, 0
    with tempfile.TemporaryDirectory(prefix="shipsim-bench-sweep-") as tmp:
        # per-member overhead, measured directly: everything a member does besides scenario.run (validating its
        # config, reading the products out of the result, writing its chunks), plus the sweep's set-up per member
        from shipsim import config
        from shipsim.sweep import store

        t0 = time.perf_counter()
        spec.validate(d, source=src)
        ds, enc = store.template(sw)
        store.create(sw, Path(tmp) / "probe.zarr", ds, enc)
        t_setup = time.perf_counter() - t0
        extra = []
        for i in (0, n // 2, n - 1):
            md = sw.member_dict(i)
            res = scenario.run(config.validate(md))
            t0 = time.perf_counter()
            config.validate(md)
            vals = engine.member_values(res, sw.spectrogram_cases, sw.products)
            vals.update(error="", done=True, config_json="{}", software=engine.software(), wall_s=0.0)
            store.write_member(Path(tmp) / "probe.zarr", sw.index(i), vals)
            extra.append(time.perf_counter() - t0)
        t_over = float(np.median(extra)) + t_setup / n
        shutil.rmtree(Path(tmp) / "probe.zarr")
        for kind, w in (("serial", 1), ("local", 2)):
            path = Path(tmp) / f"{kind}.zarr"
            t0 = time.perf_counter()
            summ = engine.run_sweep(sw, path, executor=kind, workers=w, log=lambda s: None)
            walls[kind] = time.perf_counter() - t0
            if summ["done"] != n:
                raise RuntimeError(f"bench sweep: {n - summ['done']} members failed ({kind})")
            if kind == "serial":
                size = sum(f.stat().st_size for f in path.rglob("*") if f.is_file())
            shutil.rmtree(path)
    load1 = os.getloadavg()
    what = (f"{'reduced example' if quick else 'example'} sweep, {n} members ({' x '.join(map(str, sw.shape))}), "
            f"{sw.base.num_pulses} pulses x {len(sw.cases)} cases each")
    sp = walls["serial"] / walls["local"]
    load = f"load average {load0[0]:.1f} before, {load1[0]:.1f} after, {os.cpu_count()} cores"
    return [("sweep, serial (this process)", what, walls["serial"], f"{walls['serial'] / n:.3f} s per member"),
            ("sweep, local executor, 2 workers (cluster start included)", what, walls["local"],
             f"speed-up {sp:.2f}x over serial (goal >= 1.7x: {'met' if sp >= 1.7 else 'not met'}); {load}"),
            ("sweep per-member overhead", "config validation + products out of the result + chunk writes, and the "
             "sweep's set-up (grid validation, template) per member", t_over,
             f"{100 * t_over / (walls['serial'] / n):.1f} % of a serial member's {walls['serial'] / n:.3f} s"),
            ("sweep store size per member", f"on disk (Zarr, default compression), {n} members", 0.0,
             f"{size / n / 1024:.0f} KiB per member ({size / 2**20:.1f} MiB in all)")]


def bench_isar(quick=False):
    """ISAR: time per image of a 512-pulse window with 256 range cells (``quick``: 128 x 64), each stage timed:
    echoes of 60 points turned at 0.03 rad/s with an injected range walk (3 bins) and phase error (1.7 rad rms)."""
    from shipsim.constants import C0
    from shipsim.isar import compensation as comp
    from shipsim.isar import formation, metrics, scaling, truth
    from shipsim.radar.echo import synthesize_compressed
    from shipsim.radar.waveform import LFMPulse

    n, nb = (128, 64) if quick else (512, 256)
    prf, lam, fs = 500.0, C0 / 9.4e9, 360e6
    sp = C0 / (2 * fs)
    rng = np.random.default_rng(0)
    body = np.column_stack([rng.uniform(-0.4, 0.4, 60) * nb * sp, rng.uniform(-4, 4, 60), rng.uniform(0, 8, 60)])
    t = np.arange(n) / prf
    u = np.linspace(-1, 1, n)
    ang = 0.03 * (t - t[n // 2])
    c, s_ = np.cos(ang), np.sin(ang)
    R = np.zeros((n, 3, 3))
    R[:, 0, 0], R[:, 0, 1], R[:, 1, 0], R[:, 1, 1], R[:, 2, 2] = c, -s_, s_, c, 1.0
    ref = np.tile([5000.0, 0.0, 0.0], (n, 1))
    pos = ref[:, None, :] + np.einsum("pij,nj->pni", R, body)
    radar = np.array([0.0, 0.0, 20.0])
    walk = 3 * u ** 2 * sp
    L = 2 * np.linalg.norm(pos - radar, axis=2) + 2 * walk[:, None]
    amp = np.exp(1j * (4 * u ** 2 + 2 * u ** 3 + np.sin(2 * math.pi * 1.3 * u)))[:, None] * np.ones((1, 60))
    tau0 = 2 * (5000.0 - nb * sp / 2) / C0
    echo = synthesize_compressed(L, amp, lam, fs, tau0, LFMPulse(300e6, 1e-6, fs, "hann"), nb)
    size = f"{n} pulses x {nb} cells"
    rows, times = [], {}
    stages = [("range alignment: correlation", lambda: comp.align_correlation(echo)),
              ("range alignment: minimum entropy", lambda: comp.align_entropy(echo)),
              ("autofocus: dominant scatterer", lambda: comp.dominant_scatterer(echo)),
              ("autofocus: PGA", lambda: comp.phase_gradient_autofocus(echo)),
              ("autofocus: minimum entropy (free, 100 it.)", lambda: comp.min_entropy_autofocus(echo, maxiter=100)),
              ("formation: range-Doppler (nfft 2N)", lambda: formation.range_doppler_image(echo, prf, "hann", 2 * n)),
              ("formation: STFT RID (N/4, hop N/16)", lambda: formation.range_instantaneous_doppler(
                  echo, prf, n // 4, n // 16)),
              ("formation: SPWVD at 1 instant", lambda: formation.spwvd_image(echo, prf, [n // 2])),
              ("truth of the window", lambda: truth.window_truth(t, np.tile([0, 0, 0.03], (n, 1)), ref, R, pos,
                                                                 radar, lam)),
              ("cross-range scaling (chirp rates)", lambda: scaling.omega_from_chirp_rates(echo, prf,
                                                                                          np.arange(nb) * sp, lam)),
              ("metrics: contrast + entropy", lambda: metrics.all_metrics(
                  formation.range_doppler_image(echo, prf)[1]))]
    for name, fn in stages:
        times[name] = _best(fn, 1 if "minimum entropy (free" in name else 3)
        rows.append((f"isar {name}", size, times[name], ""))
    per_image = (times["range alignment: correlation"] + times["autofocus: PGA"]
                 + times["formation: range-Doppler (nfft 2N)"] + times["metrics: contrast + entropy"])
    rows.append(("isar image (correlation + PGA + range-Doppler + metrics)", size, per_image,
                 f"{1 / per_image:.1f} images/s"))
    return rows


def main(args):
    which = args.which
    if args.out:
        from shipsim.io import check_writable
        check_writable(args.out, getattr(args, "overwrite", False))
        if which in ("all", "accuracy"):
            check_writable(Path(args.out).parent / "figures" / "accuracy.png", getattr(args, "overwrite", False))
    import sys

    print(f"shipsim bench {which}: expected about {human_duration(expected_s(which, args.quick))} on 2 cores "
          "(idle; up to 3x under load; docs/benchmarks.md)", file=sys.stderr, flush=True)
    rows = []
    if which in ("all", "motion"):
        rows += bench_motion(args.quick)
    if which in ("all", "radar"):
        rows += bench_radar(args.quick)
    if which in ("all", "rt"):
        rows += bench_rt(args.quick)
    if which in ("all", "po"):
        rows += bench_po(args.quick)
        rows += bench_po_wideband(args.quick)
    if which in ("all", "startup"):
        rows += bench_startup(args.quick)
    if which in ("all", "isar"):
        rows += bench_isar(args.quick)
    if which == "sweep":  # not in "all": it runs the whole example sweep twice (minutes)
        rows += bench_sweep(args.quick)
    if which in ("all", "accuracy"):
        from shipsim.studies.accuracy import bench_accuracy
        rows += bench_accuracy(args)
    if which in ("all", "clutter"):
        from shipsim.studies.clutter_bench import bench_clutter
        rows += bench_clutter(args.quick)
    lines = [f"machine: {platform.processor() or platform.machine()}, python {platform.python_version()}, "
             f"numpy {np.__version__}", "", "| benchmark | size | time [s] | result |", "|---|---|---|---|"]
    for name, size, t, res in rows:
        lines.append(f"| {name} | {size} | {t:.3f} | {res} |")
    text = "\n".join(lines)
    print(text)
    if args.out:
        from shipsim.io import atomic_write
        atomic_write(args.out, lambda tmp: Path(tmp).write_text(text + "\n"), overwrite=True)
    return 0
