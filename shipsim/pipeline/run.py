"""The orchestrator: build -> simulate -> process, composed (each stage in its own module).

:func:`run` is all a caller needs: ``run(cfg)`` returns a :class:`RunResult`; ``progress`` is a callable
``progress(done, total, message)`` (the CLI passes a tqdm bar). Nothing here is physics; nothing is global: two runs
in two threads share no mutable state.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Callable, Optional

import numpy as np

from . import build as _build
from .process import PRODUCTS, alias_message, reference_snr_db
from .simulate import CaseMotion, simulate

if TYPE_CHECKING:  # annotations only
    from ..motion.synthesis import MotionModel, MotionSeries
    from ..radar.processing import DopplerStats, Spectrogram
    from ..radar.radar import Radar
    from ..sea.spectra import WaveSpectrum
    from ..ship.scatterers import ScattererSet
    from .plan import Plan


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
    spectrogram: "Spectrogram"
    rd: tuple | None
    raw: np.ndarray | None
    metrics: dict
    #: motion rows evaluated (3 per enabled DOF: displacement, rate, acceleration)
    rows_synthesized: int = 0
    #: ISAR images and their truth (:func:`shipsim.isar.product.isar_case`), or None
    isar: dict | None = None


@dataclass
class CaseState:
    """What the orchestrator accumulates for one case while its blocks arrive: the motion ``series``, ``echo``
    [P, Nb] complex (None when streamed and not needed), ``doppler`` [P, N] [Hz] (None when streamed), ``raw``
    [P, Nb + N_p - 1] or None, the slow-time signal ``slow_time`` [P] (None for incoherent range bins), the
    first coherent interval ``first_cpi`` [C, Nb], the running Doppler ``stats``
    (:class:`shipsim.radar.processing.DopplerStats`), and the ``products`` computed at the end."""

    series: "MotionSeries"
    echo: np.ndarray | None
    doppler: np.ndarray | None
    raw: np.ndarray | None
    slow_time: np.ndarray | None
    first_cpi: np.ndarray
    stats: "DopplerStats"
    products: dict = field(default_factory=dict)


@dataclass
class RunResult:
    """A whole run: its ``plan`` (:class:`shipsim.pipeline.plan.Plan`; the resolved scenario as JSON in
    ``plan.provenance``), pulse times ``t`` [s] [P], range axis ``ranges`` [m] [Nb], the scatterer set, the
    radar, per-case results, the frozen-sea ``model``, the ``spectrum`` and ``rao``, and run-level ``info``:
    ``snr_reference_db``, ``timing_s`` (build, motion, paths, echo, process, total [s]), ``aliasing`` and
    ``notices`` (one-line messages), ``paths_dropped`` (path columns culled before synthesis, counted per block
    and case), and for backends that keep statistics ``traced`` and ``backend_stats``."""

    plan: "Plan"
    t: np.ndarray
    ranges: np.ndarray
    scatterers: "ScattererSet"
    radar: "Radar"
    cases: list[CaseResult]
    info: dict = field(default_factory=dict)
    model: Optional["MotionModel"] = None
    spectrum: Optional["WaveSpectrum"] = None
    rao: Optional[Callable] = None

    @property
    def resolved_config(self):
        """The resolved scenario as a plain dict (every key, defaults filled in), from the plan's provenance."""
        import json

        return json.loads(self.plan.provenance)

    @property
    def name(self):
        return self.plan.name

    def to_dataset(self):
        """The xarray Dataset of the run (:func:`shipsim.io.to_dataset`)."""
        from ..io import to_dataset

        return to_dataset(self)


def run(cfg, progress=None, keep_raw=None, plan=None, sink=None):
    """Run a validated scenario (:class:`shipsim.config.Scenario`, or a mapping validated here). Returns
    :class:`RunResult`.

    ``progress``: None, or a callable ``progress(done, total, message)`` with pulses done over all cases;
    ``keep_raw``: override ``outputs.raw_iq``; ``plan``: the :func:`shipsim.pipeline.build.plan` of ``cfg`` when
    the caller has it already (``cfg`` may then be None); ``sink``: a :class:`shipsim.io.ResultWriter` (open) to
    stream the echoes and the per-scatterer Doppler into block by block, in bounded memory (the cases' ``echo``,
    ``doppler`` and ``raw`` are then None, except ``echo`` with ``processing.range_bins: incoherent``)."""
    t_start = time.perf_counter()
    if plan is None:
        if isinstance(cfg, dict):
            from ..config import validate

            cfg = validate(cfg)
        plan = _build.plan(cfg, to_file=sink is not None)
    return execute(plan, progress=progress, keep_raw=keep_raw, sink=sink, t_start=t_start)


def execute(plan, progress=None, keep_raw=None, sink=None, t_start=None):
    """Run a :class:`shipsim.pipeline.plan.Plan` (what :func:`run` does once it has the plan; arguments as
    there). Reads nothing but the plan."""
    t_start = time.perf_counter() if t_start is None else t_start
    for n in plan.notices:
        warnings.warn(n, NoticeWarning, stacklevel=3)
    rngs = _build.streams(plan.seed)  # fresh streams: a plan run twice gives the same result twice
    total = plan.num_pulses * len(plan.cases)
    say = progress or (lambda done, tot, msg="": None)
    say(0, total, "building the sea and the motion model")
    model = _build.build_motion(plan, rngs["motion"])
    say(0, total, f"building the {plan.backend.name} backend")
    backend = _build.build_backend(plan)
    want_raw = plan.products.raw_iq if keep_raw is None else keep_raw
    timings = {"build": time.perf_counter() - t_start}
    snr_db, i_ref = reference_snr_db(plan)
    info = {"num_pulses": plan.num_pulses, "num_range_bins": plan.window.num_bins, "num_scatterers": len(plan.scatterers),
            "num_components": model.num_components, "aliasing": [], "notices": list(plan.notices),
            "backend": plan.backend.name, "timing_s": timings, "snr_reference_db": snr_db,
            "reference_scatterer": i_ref, "paths_dropped": 0, "estimates": dict(plan.estimates.values)}
    if plan.clutter is not None:  # the clutter cell of the ship: sigma0, area, RCS, SCR, CNR
        info["clutter"] = dict(plan.clutter.summary)
    P, num_bins, N = plan.num_pulses, plan.window.num_bins, len(plan.scatterers)
    cpi = plan.cpi_pulses
    rb = plan.products.range_bins
    done = [0]

    def inner(k):
        say(done[0] + k, total, "")

    if backend.progress_within_blocks:
        backend.set_progress(inner)
    from ..radar.processing import DopplerStats, slow_time_signal

    keep = sink is None  # in memory, or streamed to the sink block by block
    # the incoherent spectrogram and the ISAR images need every bin of every pulse
    need_echo = keep or rb == "incoherent" or plan.isar is not None
    nraw = num_bins + plan.radar.pulse.num_samples - 1
    if sink is not None:
        sink.define(plan.case_names, P, num_bins, N, nraw if want_raw else None, plan.block_pulses)
    state = None
    per_case = []
    for item in simulate(plan, model, backend, rngs, raw_iq=want_raw, timings=timings):
        if isinstance(item, CaseMotion):
            state = CaseState(series=item.series, echo=np.zeros((P, num_bins), complex) if need_echo else None,
                              doppler=np.zeros((P, N)) if keep else None,
                              raw=np.zeros((P, nraw), complex) if want_raw and keep else None,
                              slow_time=None if rb == "incoherent" else np.zeros(P, complex),
                              first_cpi=np.zeros((cpi, num_bins), complex), stats=DopplerStats())
            per_case.append(state)
            continue
        b = item
        if need_echo:
            state.echo[b.sl] = b.echo
        if keep:
            state.doppler[b.sl] = b.doppler
            if b.raw is not None:
                state.raw[b.sl] = b.raw
        else:
            sink.write_block(b.case, b.sl, b.echo, b.doppler, b.raw)
        state.stats.update(b.doppler, plan.scatterers.rcs)
        if state.slow_time is not None:
            state.slow_time[b.sl] = slow_time_signal(b.echo, rb)
        if b.sl.start < cpi:
            state.first_cpi[b.sl.start:min(cpi, b.sl.stop)] = b.echo[: min(cpi, b.sl.stop) - b.sl.start]
        info["paths_dropped"] += b.paths_dropped
        done[0] += b.sl.stop - b.sl.start
        say(done[0], total, "")
    c0 = time.perf_counter()
    info["range_gate_offset"] = plan.window.offsets(P, plan.block_pulses)
    cases = []
    for case, st in zip(plan.cases, per_case):
        for prod, fn in PRODUCTS.items():
            st.products[prod] = fn(plan, st)
        met = st.products["metrics"]
        msg = alias_message(plan, case.name, met)
        if msg:
            warnings.warn(msg, AliasWarning, stacklevel=3)
            info["aliasing"].append(msg)
        s = st.series
        cases.append(CaseResult(name=case.name, dofs=list(case.dofs), motion=s.displacement, motion_rate=s.velocity,
                                echo=st.echo, doppler=st.doppler, spectrogram=st.products["spectrogram"],
                                rd=st.products["rd"], raw=st.raw, metrics=met, rows_synthesized=s.rows_synthesized,
                                isar=st.products.get("isar")))
    if backend.stats:
        info["traced"] = int(backend.stats.get("solves", 0))
        info["backend_stats"] = dict(backend.stats)
    res = RunResult(plan=plan, t=plan.t, ranges=plan.window.ranges, scatterers=plan.scatterers, radar=plan.radar,
                    cases=cases, info=info, model=model, spectrum=plan.spectrum, rao=plan.rao)
    if sink is not None:
        sink.finish(res)
    timings["process"] = time.perf_counter() - c0
    timings["total"] = time.perf_counter() - t_start
    return res
