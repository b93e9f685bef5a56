"""``shipsim bench clutter``: the cost of the sea-clutter term (per pulse and range cell) and the paper run with
clutter against without, in one run. (The sea-clutter study that writes docs/results_clutter.md is the
repository's ``studies/clutter.py``.)"""

from __future__ import annotations

import time

from shipsim.resources import example_path


def bench_clutter(quick=False):
    """Rows (name, size, seconds, result): clutter cost per pulse per range cell, and the paper run (3 cases)
    with clutter against without, in one run."""
    from shipsim import config, scenario
    from shipsim.clutter.source import ClutterSource
    from shipsim.pipeline import build

    cfg = config.load(example_path("paper_sea_state_4_clutter")).override(
        {"outputs": {"figures": False}, **({"duration_s": 2.0} if quick else {})})
    p = build.plan(cfg)
    model = build.build_motion(p)
    src = ClutterSource(p.clutter, model, build.streams(p.seed)["clutter"], p.radar)
    nb = p.window.num_bins
    t = p.t[: build.BLOCK_PULSES]
    src.block(t, 0, nb)  # warm: scipy imports, FFT plans
    src.reset()
    t0 = time.perf_counter()
    reps = 2 if quick else 5
    for _ in range(reps):
        src.block(t, 0, nb)
    dt = (time.perf_counter() - t0) / reps
    cells = t.size * (nb + 2 * src.pad)
    rows = [("clutter block (compressed)", f"{t.size} pulses x {nb} bins (+{2 * src.pad} pad)", dt,
             f"{dt / cells * 1e9:.0f} ns per pulse per patch, {dt / (t.size * nb) * 1e9:.0f} ns per pulse per "
             "output bin")]
    scenario.run(cfg.override({"duration_s": 0.2}))  # warm the compiled kernels
    t0 = time.perf_counter()
    off = scenario.run(cfg.override({"sea.clutter": "off"}))
    t_off = time.perf_counter() - t0
    t0 = time.perf_counter()
    on = scenario.run(cfg)
    t_on = time.perf_counter() - t0
    rows.append(("paper run, clutter off", f"{off.info['num_pulses']} pulses x {len(off.cases)} cases x "
                 f"{off.info['num_range_bins']} bins", t_off, ""))
    rows.append(("paper run, clutter nrl", "same", t_on,
                 f"+{t_on - t_off:.2f} s ({on.info['timing_s'].get('clutter', 0.0):.2f} s in the clutter term), "
                 f"SCR {on.info['clutter']['scr_reference_db']:.1f} dB"))
    return rows
