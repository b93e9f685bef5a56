"""The orchestrator: build -> simulate -> process, composed (each stage in its own module).

:func:`run` is all a caller needs: ``run(cfg)`` returns a :class:`RunResult`; ``progress`` is a callable
``progress(done, total, message)`` (the CLI passes a tqdm bar). Nothing here is physics; nothing is global: two runs
in two threads share no mutable state.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field

import numpy as np

from . import build as _build
from .process import PRODUCTS, alias_message, reference_snr_db
from .simulate import CaseMotion, simulate


class AliasWarning(UserWarning):
    """Micro-Doppler beyond +-PRF/2: the spectrogram folds it."""


class NoticeWarning(UserWarning):
    """Something the user should know about the run's input (one line)."""


@dataclass
class CaseResult:
    """Results of one case. Shapes: ``motion`` [6, P]; ``motion_rate`` [6, P]; ``echo`` [P, Nb] complex
    [sqrt(W)] (motion-compensated when processing.motion_compensation); ``doppler`` analytic micro-Doppler
    [P, N] [Hz]; ``spectrogram`` :class:`shipsim.radar.processing.Spectrogram`; ``rd`` (doppler [Hz] [C],
    power [C, Nb]) or None; ``raw`` [P, Nb + N_p - 1] or None; ``metrics`` dict."""

    name: str
    dofs: list
    motion: np.ndarray
    motion_rate: np.ndarray
    echo: np.ndarray
    doppler: np.ndarray
    spectrogram: object
    rd: tuple | None
    raw: np.ndarray | None
    metrics: dict
    #: motion rows evaluated (3 per enabled DOF: displacement, rate, acceleration)
    rows_synthesized: int = 0


@dataclass
class RunResult:
    """A whole run: the validated ``config`` (:class:`shipsim.config.Scenario`), pulse times ``t`` [s] [P], range
    axis ``ranges`` [m] [Nb], the scatterer set, the radar, per-case results, the frozen-sea ``model``, the
    ``spectrum`` and ``rao``, and run-level ``info``: ``snr_reference_db``, ``timing_s`` (build, motion, paths,
    echo, process, total [s]), ``aliasing`` and ``notices`` (one-line messages), ``paths_dropped`` (path columns
    culled before synthesis, counted per block and case), and for traced backends ``traced`` and
    ``backend_stats``."""

    config: object
    t: np.ndarray
    ranges: np.ndarray
    scatterers: object
    radar: object
    cases: list
    info: dict = field(default_factory=dict)
    model: object = None
    spectrum: object = None
    rao: object = None

    def to_dataset(self):
        """The xarray Dataset of the run (:func:`shipsim.io.to_dataset`)."""
        from ..io import to_dataset

        return to_dataset(self)


def run(cfg, progress=None, keep_raw=None, plan=None, sink=None):
    """Run a validated scenario (:class:`shipsim.config.Scenario`). Returns :class:`RunResult`.

    ``progress``: None, or a callable ``progress(done, total, message)`` with pulses done over all cases;
    ``keep_raw``: override ``outputs.raw_iq``; ``plan``: the :func:`shipsim.pipeline.build.plan` of ``cfg`` when
    the caller has it already; ``sink``: a :class:`shipsim.io.ResultWriter` (open) to stream the echoes and the
    per-scatterer Doppler into block by block, in bounded memory (the cases' ``echo``, ``doppler`` and ``raw`` are
    then None, except ``echo`` with ``processing.range_bins: incoherent``)."""
    t_start = time.perf_counter()
    if isinstance(cfg, dict):
        from ..config import validate

        cfg = validate(cfg)
    p = plan if plan is not None and plan.cfg is cfg else _build.plan(cfg, streamed=sink is not None)
    for n in p.notices:
        warnings.warn(n, NoticeWarning, stacklevel=2)
    total = p.num_pulses * len(p.cases)
    say = progress or (lambda done, tot, msg="": None)
    say(0, total, "building the sea and the motion model")
    model = _build.build_motion(p)
    say(0, total, f"building the {cfg.backend} backend")
    backend = _build.build_backend(p)
    want_raw = cfg.outputs.raw_iq if keep_raw is None else keep_raw
    timings = {"build": time.perf_counter() - t_start}
    snr_db, i_ref = reference_snr_db(p)
    info = {"num_pulses": p.num_pulses, "num_range_bins": p.window.num_bins, "num_scatterers": len(p.scatterers),
            "num_components": model.num_components, "aliasing": [], "notices": list(p.notices),
            "backend": cfg.backend, "timing_s": timings, "snr_reference_db": snr_db, "reference_scatterer": i_ref,
            "paths_dropped": 0, "estimates": dict(p.estimates)}
    if getattr(p, "clutter", None) is not None:  # the clutter cell of the ship: sigma0, area, RCS, SCR, CNR
        info["clutter"] = dict(p.clutter.summary)
    P, nb, N = p.num_pulses, p.window.num_bins, len(p.scatterers)
    cpi = min(cfg.processing.cpi_pulses, P)
    rb = cfg.processing.range_bins
    done = [0]

    def inner(k):
        say(done[0] + k, total, "")

    if backend.progress_within_blocks:
        backend.set_progress(inner)
    from ..radar.processing import DopplerStats, slow_time_signal

    keep = sink is None  # in memory, or streamed to the sink block by block
    need_echo = keep or rb == "incoherent"  # the incoherent spectrogram needs every bin of every pulse
    if sink is not None:
        sink.define([c[0] for c in p.cases], P, nb, N, nb + p.radar.pulse.num_samples - 1 if want_raw else None,
                    _build.BLOCK_PULSES)
    state = {}
    per_case = []
    for item in simulate(p, model, backend, raw_iq=want_raw, timings=timings):
        if isinstance(item, CaseMotion):
            state = {"series": item.series, "echo": np.zeros((P, nb), complex) if need_echo else None,
                     "doppler": np.zeros((P, N)) if keep else None, "stats": DopplerStats(),
                     "slow_time": None if rb == "incoherent" else np.zeros(P, complex),
                     "first_cpi": np.zeros((cpi, nb), complex),
                     "raw": (np.zeros((P, nb + p.radar.pulse.num_samples - 1), complex) if want_raw and keep
                             else None)}
            per_case.append(state)
            continue
        b = item
        if need_echo:
            state["echo"][b.sl] = b.echo
        if keep:
            state["doppler"][b.sl] = b.doppler
            if b.raw is not None:
                state["raw"][b.sl] = b.raw
        else:
            sink.write_block(b.case, b.sl, b.echo, b.doppler, b.raw)
        state["stats"].update(b.doppler, p.scatterers.rcs)
        if state["slow_time"] is not None:
            state["slow_time"][b.sl] = slow_time_signal(b.echo, rb)
        if b.sl.start < cpi:
            state["first_cpi"][b.sl.start:min(cpi, b.sl.stop)] = b.echo[: min(cpi, b.sl.stop) - b.sl.start]
        info["paths_dropped"] += b.paths_dropped
        done[0] += b.sl.stop - b.sl.start
        say(done[0], total, "")
    c0 = time.perf_counter()
    info["range_gate_offset"] = p.window.offsets(P, _build.BLOCK_PULSES)
    cases = []
    for (name, dofs), st in zip(p.cases, per_case):
        for prod, fn in PRODUCTS.items():
            st[prod] = fn(p, st)
        msg = alias_message(p, name, st["metrics"])
        if msg:
            warnings.warn(msg, AliasWarning, stacklevel=2)
            info["aliasing"].append(msg)
        s = st["series"]
        cases.append(CaseResult(name, list(dofs), s.displacement, s.velocity, st["echo"], st["doppler"],
                                st["spectrogram"], st["rd"], st["raw"], st["metrics"],
                                getattr(s, "rows_synthesized", 0)))
    if backend.stats:
        info["traced"] = int(backend.stats.get("solves", 0))
        info["backend_stats"] = dict(backend.stats)
    res = RunResult(cfg, p.t, p.window.ranges, p.scatterers, p.radar, cases, info, model, p.spectrum, p.rao)
    if sink is not None:
        sink.finish(res)
    timings["process"] = time.perf_counter() - c0
    timings["total"] = time.perf_counter() - t_start
    return res
