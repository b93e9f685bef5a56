"""The clutter echo term: :class:`ClutterCells` (what the plan knows: per range patch its geometry, sigma0, area,
power and K shape; the ship's SCR) and :class:`ClutterSource` (the generator the simulate stage calls block by
block, from the run's ``clutter`` random stream).

Synthesis: the sea of every range bin (spacing dR = c / (2 f_s)) is one patch at the bin's delay with complex
amplitude c = sqrt(P) s exp(j phi): P the mean received power of its sea area (radar equation with
sigma0 x area; zero where no sea is at the bin's range), s the two-line Bragg speckle at +-f_B of the patch's own
grazing angle, phi the long-wave phase -(4 pi / lambda) (radial displacement + Stokes drift x t, both radial at
the patch's grazing angle). The compressed echo is the patches convolved with the compressed response sampled at
the bin spacing (the same response as a point scatterer's), each compressed bin k multiplied by sqrt(tau_k) of
its gamma texture, so the range cell's intensity is K with the configured shape. The raw IQ is the patches,
each with its own texture sqrt(tau) of the shape corrected for the matched filter's average
(:func:`shipsim.clutter.texture.patch_shape`), convolved with the sampled pulse and compressed by the same matched
filter. Every case of a run sees the same clutter (one sea): the source restarts its stream at each case.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields

import numpy as np

from ..constants import C0
from . import geometry as geo
from . import texture as tex
from .reflectivity import check_validity, sigma0
from .spectrum import WaveField, bragg_frequency, bragg_weights


@dataclass(frozen=True)
class ClutterCells:
    """Patches of the run, absolute index a = a0 .. a0 + n - 1 (bin k of block b is a = shift[b] + k):
    ``ranges`` [m], ``psi`` grazing [rad] (0 where no sea is at the bin's range), ``sigma0`` [-], ``area`` sea
    area per bin [m^2], ``power`` mean received power per patch [W] (0 without sea), ``nu`` K shape [-] of the
    compressed range cell's intensity (what the user sees). ``summary``: scalars of the ship's cell (sigma0_db,
    grazing_deg, cell_area_m2 (noise-equivalent compressed cell), clutter_rcs_m2, nu, scr_reference_db,
    scr_ship_db, cnr_db, bragg_hz)."""
    # frozen, arrays read-only (the plan carries the cells; :func:`shipsim.frozen.freeze`)

    model: str
    a0: int
    ranges: np.ndarray
    psi: np.ndarray
    sigma0: np.ndarray
    area: np.ndarray
    power: np.ndarray
    nu: np.ndarray
    pad: int
    response: np.ndarray
    summary: Mapping = field(default_factory=dict)
    options: Mapping = field(default_factory=dict)

    def __post_init__(self):
        from ..frozen import freeze

        for f in fields(self):
            object.__setattr__(self, f.name, freeze(getattr(self, f.name)))

    def span(self, shift, nb, pad):
        """Slice of the patch arrays for a block gated at ``shift`` with ``nb`` bins and ``pad`` bins each side
        (at most :attr:`pad`)."""
        lo = int(shift) - pad - self.a0
        return slice(lo, lo + nb + 2 * pad)


@dataclass(frozen=True, kw_only=True)
class ClutterInputs:
    """What the clutter model takes from the scenario (built by :func:`shipsim.pipeline.build.build_clutter`):
    ``model`` ('nrl', 'git', 'hybrid'), ``polarization`` ('V'/'H'), one-way 3 dB beamwidths
    ``azimuth_beamwidth`` and ``elevation_beamwidth`` [rad], ``earth`` ('flat' or '4/3'), ship ``course`` [rad],
    wave encounter angle ``chi`` [rad], K ``shape`` [-] (None: the empirical model), texture decorrelation
    ``texture_time_s`` [s] and ``texture_length_m`` [m], Bragg-line ``velocity_spread_m_s`` [m/s]; ``raw_iq``
    whether the run keeps raw IQ (its clutter then spans a pulse length beyond the window each side)."""

    model: str
    polarization: str
    azimuth_beamwidth: float
    elevation_beamwidth: float
    earth: str
    course: float
    chi: float
    shape: float | None
    texture_time_s: float
    texture_length_m: float
    velocity_spread_m_s: float
    raw_iq: bool = False


def build_cells(inputs, radar, window, track, scatterers, hs, sea_state):
    """:class:`ClutterCells` of a run from :class:`ClutterInputs` and plain parameters (``hs`` [m],
    ``sea_state``); warnings outside a model's validity are
    :class:`shipsim.clutter.reflectivity.ClutterValidityWarning`."""
    earth = inputs.earth
    lam = radar.wavelength
    h = float(radar.position[2])
    pol = inputs.polarization
    az = inputs.azimuth_beamwidth
    el = inputs.elevation_beamwidth
    table, m, os_ = radar.pulse.response_table
    resp = table[::os_].copy()  # T(q), q = -M..M: the compressed response at integer bin offsets
    half_n = (radar.pulse.num_samples - 1) // 2
    pad = max(m, 2 * half_n + 1)  # the raw route needs a pulse length each side; compressed M
    sp = window.spacing
    a0 = int(window.shift.min()) - pad
    n = int(window.shift.max() - window.shift.min()) + window.num_bins + 2 * pad
    r = window.tau0 * C0 / 2 + (a0 + np.arange(n)) * sp
    psi = geo.grazing_angle(h, r, earth)
    # a bin holds sea only where the sea surface is at its range: beyond the radar height and inside the horizon.
    # The others (a raw-IQ pad reaching below the radar height, ranges past the horizon) hold no patch: zero power,
    # and a placeholder grazing angle of 0 that no formula's result survives (their power is zero)
    sea = np.isfinite(psi) & (r > h)
    psi = np.where(sea, psi, 0.0)
    p0 = np.asarray(track.mean_position(np.zeros(1))[0], float)
    rp = np.asarray(radar.position, float)
    r_ship = float(np.linalg.norm(p0 - rp))
    bore = geo.depression_angle(h, r_ship, earth)
    elw = geo.two_way_pattern(geo.depression_angle(h, r, earth) - bore, el)
    # wind (= mean wave) direction against the look: the waves of the run travel to beta_w = course + pi - chi
    beta = inputs.course + math.pi - inputs.chi
    phi = beta + math.pi  # upwind direction (where the waves come from); the look is along +x
    # the validity notice covers the cells the run uses: the window and the pad of its route (the compressed
    # response's half length M, or a pulse length with raw IQ), sea cells only
    used = pad if inputs.raw_iq else m
    span = np.zeros(n, bool)
    span[pad - used:n - pad + used] = True
    check_validity(inputs.model, psi[span & sea], radar.carrier, sea_state)
    s0 = np.zeros(n)
    s0[sea] = sigma0(inputs.model, psi[sea], radar.carrier, pol, sea_state, hs, phi=phi, warn=False)
    area = np.where(sea, geo.cell_area(r, psi, sp, az, elw), 0.0)
    power = radar.received_power(s0 * area, r)
    # the ship's cell at t = 0
    k = int(np.argmin(np.abs(r - r_ship)))
    if inputs.shape is not None:
        nu = np.full(n, float(inputs.shape))
    else:
        nu = tex.ward_shape(psi, area * np.sum(np.abs(resp) ** 2) / np.abs(resp[m]) ** 2, pol,
                            swell_angle=beta)
        nu = np.where(sea, nu, nu[k])  # no sea: any shape (zero power); the ship's keeps the tables few
    eq = float(np.sum(np.abs(resp) ** 2) / np.abs(resp[m]) ** 2)  # noise-equivalent cell length in bins
    a_cell = float(area[k]) * eq
    rcs_c = float(s0[k]) * a_cell
    rcs = np.asarray(scatterers.rcs, float)
    p_c = float(power[k]) * float(np.sum(np.abs(resp) ** 2))
    summary = {
        "clutter_model": inputs.model, "sigma0_db": 10 * math.log10(max(float(s0[k]), 1e-300)),
        "grazing_deg": math.degrees(float(psi[k])), "cell_area_m2": a_cell, "clutter_rcs_m2": rcs_c,
        "nu": float(nu[k]), "bragg_hz": float(bragg_frequency(lam, psi[k])),
        "scr_reference_db": 10 * math.log10(float(rcs.max()) / max(rcs_c, 1e-300)),
        "scr_ship_db": 10 * math.log10(float(rcs.sum()) / max(rcs_c, 1e-300)),
        "cnr_db": 10 * math.log10(max(p_c, 1e-300) / radar.noise_power),
        "sea_state": float(sea_state), "hs_m": float(hs)}
    options = {"r_ship": r_ship, "k_ship": k, "az": az, "earth": earth,
               "texture_time_s": inputs.texture_time_s, "texture_length_m": inputs.texture_length_m,
               "velocity_spread_m_s": inputs.velocity_spread_m_s, "course": inputs.course, "p0": p0}
    return ClutterCells(inputs.model, a0, r, psi, s0, area, power, nu, pad, resp, summary, options)


class ClutterSource:
    """Block-by-block compound-K clutter of a run (module docstring). ``cells``: :class:`ClutterCells`;
    ``model``: the run's MotionModel (its waves); ``rng``: the run's ``clutter`` generator; ``radar``;
    ``raw_iq``: the raw route (textured patches through the pulse) instead of the compressed one. Attributes the
    tests read: ``f_bragg_cells`` [Hz] [n] each patch's Bragg frequency, ``f_bragg`` [Hz] the ship's cell's,
    ``nu_patch`` [-] the ship's cell's patch texture shape (= its nu on the compressed route)."""

    def __init__(self, cells, model, rng, radar, raw_iq=False):
        o = cells.options
        self.cells, self.radar = cells, radar
        self.raw_iq = raw_iq
        self.seed = int(rng.integers(2**63 - 1))
        lam = radar.wavelength
        self.lam = lam
        self.prf = radar.prf
        k = o["k_ship"]
        psi0 = float(cells.psi[k])
        self.wave = WaveField(model.omega, model.chi, model.wave_coef, o["course"], o["p0"])
        self.sy = geo.footprint_sigma(cells.ranges, o["az"])
        resp = cells.response
        eq = float(np.sum(np.abs(resp) ** 2) / np.max(np.abs(resp)) ** 2) * radar.bin_spacing
        self.sx = np.full(cells.ranges.size, eq / math.sqrt(2 * math.pi))
        tot, res = self.wave.velocity_variance(psi0, float(self.sx[k]), float(self.sy[k]))
        self.var_total, self.var_resolved = tot, res
        self.sigma_v = o["velocity_spread_m_s"]
        self.sigma_f = math.sqrt((2 * self.sigma_v / lam) ** 2 + (2 / lam) ** 2 * max(tot - res, 0.0))
        # every patch has its own Bragg pair at +-sqrt(g cos psi / (pi lambda)) of its own grazing angle [n];
        # f_bragg is the ship's cell's (its model moments)
        self.f_bragg_cells = np.asarray(bragg_frequency(lam, cells.psi), float)
        self.f_bragg = float(self.f_bragg_cells[k])
        delta = self.wave.mean_direction - math.pi  # wave travel against the direction towards the radar (-x)
        self.w_plus, self.w_minus = bragg_weights(delta) if np.any(model.wave_coef) else (0.5, 0.5)
        self.f_stokes = -(2 / lam) * math.cos(psi0) * float(self.wave.stokes[0])
        nu_ref = float(cells.nu[k])
        self.nu_ref = nu_ref
        tt, tl = o["texture_time_s"], o["texture_length_m"]
        # the shape nu is the compressed range cell's (what the user sees; Ward's empirical nu is fitted to such
        # cells). The compressed route applies the texture to the compressed cell, so its intensity is exactly
        # K(nu). The raw route must texture the sea patches (a pulse spans many of them); the matched filter then
        # averages correlated patch textures with weights |T(q)|^2, so its patches get the shape nu_patch < nu
        # whose average has the variance 1 / nu (:func:`shipsim.clutter.texture.patch_shape`), the ratio
        # nu_patch / nu of the ship's cell applied to every cell.
        if raw_iq:
            nu_p, self.b_range = tex.patch_shape(nu_ref, np.abs(resp) ** 2, radar.bin_spacing, tl)
            nu_tex = cells.nu * (nu_p / nu_ref)
        else:
            nu_p = nu_ref
            self.b_range = math.exp(-radar.bin_spacing / tex.gaussian_scale(nu_ref, tl))
            nu_tex = cells.nu
        self.nu_patch = nu_p
        self.a_time = math.exp(-1 / (self.prf * tex.gaussian_scale(nu_p, tt)))
        # Gaussian line: power spectrum exp(-f^2 / (2 sigma_f^2)) <- FIR h[n] ~ exp(-n^2 / (2 sigma_n^2))
        sig_n = self.prf / (2 * math.sqrt(2) * math.pi * max(self.sigma_f, 1e-6))
        half = int(min(math.ceil(4 * sig_n), 20000))
        n = np.arange(-half, half + 1)
        h = np.exp(-n * n / (2 * sig_n**2)) if sig_n > 1e-3 else (n == 0).astype(float)
        self.fir = h / math.sqrt(np.sum(h * h))
        half_n = (radar.pulse.num_samples - 1) // 2
        self.half_n = half_n
        self.pad = cells.pad if raw_iq else (cells.response.size - 1) // 2
        if raw_iq:
            # the sampled pulse as the raw kernel synthesises it (a path at bin 0's delay, propagation phase off)
            from ..radar.echo import synthesize_raw

            L = np.array([[2000.0]])
            raw = synthesize_raw(L, np.ones((1, 1), complex), lam, radar.fs, L[0, 0] / C0 - half_n / radar.fs,
                                 radar.pulse, 2 * half_n + 1)
            self.pulse_raw = (raw[0] / np.exp(-2j * math.pi * L[0, 0] / lam)).astype(complex)
        self.nu_q = np.exp(np.round(np.log(nu_tex) / 0.005) * 0.005)
        self._g_nodes = np.linspace(-8.5, 8.5, 4097)
        self._tables = {}
        self.reset()

    # -- model values the tests compare with ---------------------------------------------------------------
    def model_moments(self):
        """(centroid [Hz], rms width [Hz]) of the long-term clutter spectrum of the ship's cell (module
        :mod:`shipsim.clutter.spectrum`), without motion compensation."""
        d = self.w_plus - self.w_minus
        c = self.f_stokes + self.f_bragg * d
        var = self.sigma_f**2 + self.f_bragg**2 * (1 - d * d) + (2 / self.lam) ** 2 * self.var_resolved
        return c, math.sqrt(var)

    def reset(self):
        """Restart the stream and the state (each case of a run sees the same sea)."""
        self.rng = np.random.Generator(np.random.PCG64(self.seed))
        self.state = None
        self.pulse0 = 0

    def _state_for(self, sl_span):
        """Texture and speckle memory for the patches of ``sl_span`` (kept from the previous block where the
        gate overlaps it, fresh draws elsewhere)."""
        lo, hi = sl_span.start, sl_span.stop
        n = hi - lo
        L = self.fir.size - 1
        rng = self.rng
        g = rng.standard_normal(n)
        g = self._range_ar(g[None, :])[0]
        mem = (rng.standard_normal((2, L, n)) + 1j * rng.standard_normal((2, L, n))) * math.sqrt(0.5)
        if self.state is not None:
            plo, phi_, pg, pmem = self.state
            a, b = max(lo, plo), min(hi, phi_)
            if b > a:
                g[a - lo:b - lo] = pg[a - plo:b - plo]
                mem[:, :, a - lo:b - lo] = pmem[:, :, a - plo:b - plo]
        return g, mem

    def _texture(self, g, sl):
        """tau = F_nu^-1(Phi(g)) per patch column, by linear interpolation in g of a table per distinct shape
        (shapes quantised to 0.5 % steps in ln nu; 4097 nodes over |g| <= 8.5, below 2e-6 of the tails)."""
        nuq = self.nu_q[sl]
        out = np.empty_like(g)
        for v in np.unique(nuq):
            tab = self._tables.get(v)
            if tab is None:
                tab = self._tables[v] = tex.texture_from_gaussian(v, self._g_nodes)
            cols = np.nonzero(nuq == v)[0]
            out[:, cols] = np.interp(g[:, cols].ravel(), self._g_nodes, tab).reshape(g.shape[0], cols.size)
        return out

    def _range_ar(self, w):
        """Unit-variance AR(1) along range (axis 1) with coefficient ``b_range``."""
        from scipy.signal import lfilter

        b = self.b_range
        s = math.sqrt(1 - b * b)
        x = w.copy()
        x[:, 0] /= s if s > 0 else 1.0
        return lfilter([s], [1.0, -b], x, axis=1) if s > 0 else np.repeat(w[:, :1], w.shape[1], axis=1)

    def components(self, t, shift, nb):
        """One block's patch fields: (texture tau [b, n], speckle s [b, n], phase phi [b, n] [rad], slice of
        the cells) for pulse times ``t`` [s] [b] and the gate ``shift`` with ``nb`` bins; advances the state."""
        from scipy.signal import fftconvolve

        cells = self.cells
        sl = cells.span(shift, nb, self.pad)
        b = t.size
        g0, mem = self._state_for(sl)
        n = g0.size
        rng = self.rng
        # texture: AR(1) in time of range-correlated innovations, then the gamma copula
        w = self._range_ar(rng.standard_normal((b, n)))
        a = self.a_time
        s = math.sqrt(1 - a * a)
        g = np.empty((b, n))
        prev = g0
        for i in range(b):
            prev = a * prev + s * w[i]
            g[i] = prev
        tau = self._texture(g, sl)
        # speckle: two Gaussian-spectrum lines at +-f_B (FIR over white noise carried across blocks)
        white = (rng.standard_normal((2, b, n)) + 1j * rng.standard_normal((2, b, n))) * math.sqrt(0.5)
        full = np.concatenate([mem, white], axis=1)
        z = fftconvolve(full, self.fir[None, :, None], mode="valid", axes=1)
        L = self.fir.size - 1
        rot = np.exp(2j * math.pi * np.outer(t, self.f_bragg_cells[sl]))  # each patch's own Bragg pair [b, n]
        spk = math.sqrt(self.w_plus) * z[0] * rot + math.sqrt(self.w_minus) * z[1] * np.conj(rot)
        # long-wave phase: footprint-averaged radial displacement and the Stokes drift, radial at each patch's
        # own grazing angle
        x = cells.ranges[sl] * np.cos(cells.psi[sl])
        disp = self.wave.radial_displacement(t, x, cells.psi[sl], self.sx[sl], self.sy[sl])
        vs = np.cos(cells.psi[sl]) * float(self.wave.stokes[0])
        phase = -(4 * math.pi / self.lam) * (disp + np.outer(t, vs))
        self.state = (sl.start, sl.stop, g[-1].copy(), full[:, full.shape[1] - L:, :].copy() if L else mem)
        return tau, spk, phase, sl

    def block(self, t, shift, nb):
        """Clutter of one block: (compressed [b, nb] complex [sqrt(W)], raw [b, nb + N_p - 1] or None)."""
        from scipy.signal import fftconvolve

        tau, spk, phase, sl = self.components(t, shift, nb)
        pad = self.pad
        if self.raw_iq:
            c = np.sqrt(self.cells.power[sl][None, :] * tau) * spk * np.exp(1j * phase)
            # patch column j is bin j - pad; its pulse is centred on raw sample j - pad + half_n, so raw sample i
            # is column i + pad of the full convolution with the sampled pulse (centred on its index half_n)
            hn = self.half_n
            full = fftconvolve(c, self.pulse_raw[None, :], mode="full", axes=1)
            raw = full[:, pad:pad + nb + 2 * hn]
            return self.radar.pulse.compress(raw, axis=-1)[:, hn:hn + nb], raw
        # output bin k = sqrt(tau_k) sum_j c[j] T(k - j + pad), c the untextured patches: column k + pad + m of
        # the full convolution with T(-m..m), textured by its own cell's texture (patch column k + pad)
        c = np.sqrt(self.cells.power[sl])[None, :] * spk * np.exp(1j * phase)
        m = (self.cells.response.size - 1) // 2
        full = fftconvolve(c, self.cells.response[None, :], mode="full", axes=1)
        return full[:, pad + m:pad + m + nb] * np.sqrt(tau[:, pad:pad + nb]), None
