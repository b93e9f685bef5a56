"""Simulate stage: poses -> paths -> echoes, a generator over blocks of pulses.

For each case (its DOFs enabled on the run's one motion model), :func:`simulate` evaluates the motion, then for each
block of :data:`shipsim.pipeline.build.BLOCK_PULSES` pulses: the scatterers' poses, the backend's paths, the rules
shared by every backend, window culling, echo synthesis (compressed, or raw IQ and matched filter when asked), noise
(from the run's ``noise`` stream, block by block) and the bulk motion compensation. It yields one
:class:`EchoBlock` per block; what to keep of it is the consumer's choice (``shipsim.pipeline.run`` keeps the echoes in
memory or streams them to the result file). With ``sea.clutter`` the sea's echo
(:class:`shipsim.clutter.source.ClutterSource`, from the run's ``clutter`` stream) is added after the noise.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..backends.base import PoseBlock, apply_rules
from ..constants import C0
from .build import BLOCK_PULSES


@dataclass
class EchoBlock:
    """One block of one case. ``case`` index; ``sl`` slice of the pulses; ``echo`` [b, num_bins] complex
    [sqrt(W)] (motion-compensated when the run asks for it); ``raw`` [b, num_bins + N_p - 1] or None;
    ``doppler`` analytic micro-Doppler of the direct paths [b, num_scatterers] [Hz] (NaN where not visible; bulk
    Doppler removed with motion compensation); ``paths_dropped`` path columns culled in this block."""

    case: int
    sl: slice
    echo: np.ndarray
    raw: np.ndarray | None
    doppler: np.ndarray
    paths_dropped: int


@dataclass
class CaseMotion:
    """A case's motion series (:class:`shipsim.motion.synthesis.MotionSeries`), yielded before its blocks."""

    case: int
    series: object


def reference_track(p):
    """Two-way length of the mean-track reference point [m] [P] and its bulk Doppler [Hz] [P]."""
    rp = np.asarray(p.radar.position)
    mp = p.track.mean_position(p.t)
    ref_len = 2 * np.linalg.norm(mp - rp[None, :], axis=1)
    u_ref = (mp - rp[None, :]) / (ref_len[:, None] / 2)
    f_bulk = -(2 / p.radar.wavelength) * (u_ref @ p.track.velocity)
    return ref_len, f_bulk


def simulate(p, motion_model, backend, *, raw_iq=False, timings=None, progress=None):
    """Generator of :class:`CaseMotion` and :class:`EchoBlock` for the plan ``p`` (see the module docstring).

    ``timings``: optional dict accumulating 'motion', 'paths', 'echo' [s]; ``progress``: optional callable
    ``progress(pulses_done_increment)``, called once per block."""
    from ..radar.echo import compressed_noise, compressed_noise_fast, raw_then_compress, synthesize_compressed
    from ..radar.processing import motion_compensate
    from ..ship.kinematics import scatterer_states

    timings = timings if timings is not None else {}
    for k in ("motion", "paths", "echo"):
        timings.setdefault(k, 0.0)
    radar, win, scat, t = p.radar, p.window, p.scatterers, p.t
    nb = win.num_bins
    npulses = t.size
    mocomp = p.cfg.processing.motion_compensation
    ref_len, f_bulk = reference_track(p)
    m_half = radar.pulse.response_table[1]
    noise_on = p.cfg.radar.noise
    rng = p.streams["noise"]
    step = BLOCK_PULSES
    clutter = None
    if getattr(p, "clutter", None) is not None:  # sea.clutter: off builds nothing and draws nothing
        from ..clutter.source import ClutterSource

        clutter = ClutterSource(p.clutter, motion_model, p.streams["clutter"], radar, raw_iq=raw_iq)
        timings.setdefault("clutter", 0.0)

    def start(ci, series, s):
        """Poses, paths, culling and echo synthesis of the block at pulse ``s``."""
        sl = slice(s, min(npulses, s + step))
        tau0 = win.block_tau0(s // step, radar.fs)  # the gate of this block
        c0 = time.perf_counter()
        pos, vel, ref, vref, R, w = scatterer_states(p.track, series, scat.positions, sl, angular=True)
        block = PoseBlock(t[sl], pos, vel, ref, vref, R, w)
        paths = apply_rules(backend.paths(block), block, scat, radar.position, p.sea)
        if paths.scatterer_doppler is not None:  # a mesh backend reports its scatterer set's Doppler itself
            dop = np.array(paths.scatterer_doppler, dtype=float)
        else:
            direct = (paths.kind == 0) & (paths.scatterer >= 0)
            dop = np.full((pos.shape[0], len(scat)), np.nan)
            dop[:, paths.scatterer[direct]] = paths.doppler[:, direct]
        # cull what cannot reach the receive window (below the sea: gain 0; outside the window)
        d = (paths.length / C0 - tau0) * radar.fs
        outside = (d < -m_half) | (d > nb - 1 + m_half)
        if outside.any():
            paths.gain = np.where(outside, 0.0, paths.gain)
        keep = np.any(paths.gain != 0, axis=0)
        dropped = int(np.count_nonzero(~keep))
        if not keep.all():
            paths = paths.select(keep)
        c1 = time.perf_counter()
        timings["paths"] += c1 - c0
        amp = paths.gain * radar.amplitude_factor
        if raw_iq:
            echo = raw_then_compress(paths.length, amp, radar.wavelength, radar.fs, tau0, radar.pulse, nb)
        else:
            echo = synthesize_compressed(paths.length, amp, radar.wavelength, radar.fs, tau0, radar.pulse, nb)
        timings["echo"] += time.perf_counter() - c1
        return ci, s, sl, echo, dop, dropped

    def finish(ci, s, sl, echo, dop, dropped):
        """The block's echoes collected, noise and clutter added, checked and motion-compensated."""
        c1 = time.perf_counter()
        b = sl.stop - sl.start
        raw = None
        if raw_iq:
            echo, raw = echo
        if noise_on:
            if raw_iq:  # raw IQ asked for: noise in the raw domain, filtered with the echoes
                noise_c, noise_raw = compressed_noise(rng, b, nb, radar.pulse, radar.noise_power)
                raw += noise_raw
            else:
                noise_c = compressed_noise_fast(rng, b, nb, radar.pulse, radar.noise_power)
        if noise_on:
            echo += noise_c
        if clutter is not None:  # the sea's echo, from the run's clutter stream, block by block
            c2 = time.perf_counter()
            clut_c, clut_raw = clutter.block(t[sl], int(win.shift[min(s // step, win.shift.size - 1)]), nb)
            echo += clut_c
            if raw is not None:
                raw += clut_raw
            timings["clutter"] += time.perf_counter() - c2
        if not np.all(np.isfinite(echo)):  # never data in a result file: name what can cause it
            from ..errors import ConfigError

            k = sl.start + int(np.argmax(~np.all(np.isfinite(echo), axis=1)))
            raise ConfigError(f"ship.scatterers: the echo of case {p.cases[ci][0]!r} is not finite at pulse {k} "
                              "(check the scatterer positions and RCS, the RAOs and the radar values)")
        if mocomp:
            echo = motion_compensate(echo, ref_len[sl], radar.wavelength)
            dop -= f_bulk[sl, None]
        timings["echo"] += time.perf_counter() - c1
        if progress is not None:
            progress(b)
        return EchoBlock(ci, sl, echo, raw, dop, dropped)

    for ci, (_name, dofs) in enumerate(p.cases):
        c0 = time.perf_counter()
        series = motion_model.with_dofs(dofs).synthesize(t)
        timings["motion"] += time.perf_counter() - c0
        if clutter is not None:
            clutter.reset()  # one sea: every case sees the same clutter
        yield CaseMotion(ci, series)
        for s in range(0, npulses, step):
            yield finish(*start(ci, series, s))
