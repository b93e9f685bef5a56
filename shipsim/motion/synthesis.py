"""Motion-series synthesis (paper eq. 6-7, with the misprint corrected: amplitude sqrt(2 S dw)).

x_i(t) = sum_n A_{i,n} cos(omega_e,n t + eps_n + arg H_i(omega_n, chi_n)),
A_{i,n}^2 = 2 int_{bin n} |H_i(omega, chi)|^2 S(omega) D(chi) d omega d chi.

The sum runs over **wave** frequencies omega_n (and directions chi_n); the encounter frequency enters only the phase,
which is exact in following seas where the encounter spectrum is singular. Micro-Doppler is the rate of the motion,
so the bins resolve the displacement, rate (w_e^2 |H|^2 S) and acceleration (w_e^4 |H|^2 S) spectra of every DOF and
the encounter frequency itself; each bin's amplitude is the exact integral of |H|^2 S D over the bin (frequencies and
directions), and its frequency is placed where w_e^2 equals the bin's rate centroid, so the displacement and the
rate variances both equal the spectral integrals (docs/models.md, "Synthesis"). A small seeded jitter (a tenth of
the bin's own spread) and uniform phases come from a numpy Generator, so the same inputs give bit-identical series.
Rates and accelerations are analytic.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..errors import check_count, check_positive, short_repr
from ..sea.encounter import encounter_frequency, encounter_jacobian
from ..sea.spreading import SPREADING_KINDS, direction_quadrature
from .rao import DOFS

#: bytes of the complex phasor table per chunk (bounds memory for long records)
_CHUNK_BYTES = 32 * 2**20
#: encounter frequency [rad/s] below which bins are not refined further in relative terms (a 2 min period)
_WE_FLOOR = 0.05


@dataclass
class MotionSeries:
    """Motion time series of the six DOFs at times ``t`` [s] shape [Nt].

    ``displacement``, ``velocity``, ``acceleration``: float64 [6, Nt] in DOFS order (surge, sway, heave [m, m/s,
    m/s^2]; roll, pitch, yaw [rad, rad/s, rad/s^2]). Switched-off DOFs are zero rows (never synthesised).
    ``elevation``: wave elevation at the reference point [m] shape [Nt] (or None).
    ``rows_synthesized``: rows of the complex amplitude matrix evaluated for this series (3 per enabled DOF --
    displacement, rate, acceleration -- plus 1 for the elevation; 0 when nothing was evaluated).
    """

    t: np.ndarray
    displacement: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    enabled: tuple
    elevation: np.ndarray | None = None
    rows_synthesized: int = 0

    def __getitem__(self, dof):
        return self.displacement[DOFS.index(dof)]

    def rate(self, dof):
        """Time derivative of ``dof`` [unit/s], shape [Nt]."""
        return self.velocity[DOFS.index(dof)]

    @property
    def angles(self):
        """(roll, pitch, yaw) [rad] shape [Nt, 3]."""
        return self.displacement[3:6].T

    @property
    def angle_rates(self):
        """(roll, pitch, yaw) rates [rad/s] shape [Nt, 3]."""
        return self.velocity[3:6].T

    @property
    def translations(self):
        """(surge, sway, heave) [m] shape [Nt, 3]."""
        return self.displacement[0:3].T

    @property
    def translation_rates(self):
        """(surge, sway, heave) rates [m/s] shape [Nt, 3]."""
        return self.velocity[0:3].T


@dataclass(frozen=True, eq=False)
class MotionModel:
    """Wave components and their per-DOF complex amplitudes: the frozen random sea seen by the ship.

    ``omega`` wave frequency [rad/s] shape [N]; ``chi`` encounter angle [rad] shape [N]; ``omega_e`` [rad/s] shape
    [N] (signed); ``coef`` complex [6, N]: A_{i,n} exp(j(eps_n + arg H_i)); ``wave_coef`` complex [N]: elevation
    amplitudes with phase eps_n; ``variance`` [6]: sum |coef|^2 / 2, the exact response variance.
    ``enabled``: the DOFs :meth:`synthesize` evaluates; ``available``: the DOFs that have coefficients (the
    ``dofs`` the model was built for; default ``enabled``), from which :meth:`with_dofs` may choose.
    ``info``: build diagnostics, read-only by convention.

    Immutable: the dataclass is frozen and :meth:`synthesize` writes nothing to the model, so one model may be
    shared by cases and threads; per-case variants come from :meth:`with_dofs` (a shallow copy sharing the arrays).
    """

    omega: np.ndarray
    chi: np.ndarray
    omega_e: np.ndarray
    coef: np.ndarray
    wave_coef: np.ndarray
    variance: np.ndarray
    enabled: tuple
    speed: float
    info: dict = dataclasses.field(default_factory=dict)
    available: tuple | None = None

    def __post_init__(self):
        object.__setattr__(self, "enabled", tuple(self.enabled))
        if self.available is None:
            object.__setattr__(self, "available", self.enabled)
        else:
            object.__setattr__(self, "available", tuple(self.available))

    @property
    def num_components(self):
        return self.omega.size

    def with_dofs(self, dofs):
        """A copy of this model with only ``dofs`` enabled (same components, phases and coefficients, so each
        DOF's series is unchanged by which others are on). ``dofs``: iterable of DOF names, each one of
        ``available``; ValueError naming ``dofs`` otherwise. The copy shares the arrays and ``info``."""
        enabled = _checked_dofs(dofs)
        missing = [d for d in enabled if d not in self.available]
        if missing:
            raise ValueError(f"dofs: {short_repr(missing)} not built into this model (it has coefficients for "
                             f"{list(self.available)}); pass them to synthesize_motion(dofs=...)")
        return dataclasses.replace(self, enabled=enabled)

    def synthesize(self, t, with_elevation=False):
        """Evaluate the motion at times ``t`` [s] (1-D). Uniform ``t`` uses a chunked phasor table (no trigonometry
        per sample); otherwise direct evaluation, chunked. The phasor sums run in one fixed order (the numba kernel
        :func:`shipsim.motion._kernels.phasor_real_sum`, not BLAS), so the series are bit-identical whatever the
        BLAS or numba thread count."""
        t = np.asarray(t, dtype=float)
        if t.ndim != 1:
            raise ValueError(f"t: must be 1-D, got shape {t.shape}")
        nt = t.size
        rows = [DOFS.index(d) for d in self.enabled]
        out = [np.zeros((6, nt)) for _ in range(3)]
        elev = np.zeros(nt) if with_elevation else None
        if not rows or self.num_components == 0 or nt == 0:
            return MotionSeries(t, *out, self.enabled, elev, rows_synthesized=0)
        we = self.omega_e
        c = self.coef[rows]
        stack = [c, c * (1j * we), c * (-(we**2))]
        if with_elevation:
            stack.append(self.wave_coef[None, :])
        mat = np.concatenate(stack, axis=0)  # [3 r (+1), N]: only the enabled DOFs are synthesised
        nr = len(rows)
        chunk = max(1, min(nt, _CHUNK_BYTES // (16 * self.num_components)))
        uniform = False
        if nt > 2:
            dt = (t[-1] - t[0]) / (nt - 1)
            # a grid t0 + k dt up to rounding (np.arange): phases from t0 + k dt differ by < 1e-9 rad
            uniform = dt > 0 and float(np.max(np.abs(t - (t[0] + np.arange(nt) * dt)))) <= 1e-9 * dt
        from ._kernels import phasor_real_sum  # numba, on first use

        if uniform:  # the phasor table exp(j omega_e k dt) [N, chunk], real and imaginary parts
            from .._trig import PHASE_MAX, phasor_table

            if float(np.max(np.abs(we))) * (chunk - 1) * dt <= PHASE_MAX:  # the vectorized sine and cosine
                w = np.ascontiguousarray(we, float)
                tab_r, tab_i = phasor_table(w, dt, chunk, np.empty((w.size, chunk)), np.empty((w.size, chunk)))
            else:
                table = np.exp(1j * np.outer(we, np.arange(chunk) * dt))
                tab_r, tab_i = np.ascontiguousarray(table.real), np.ascontiguousarray(table.imag)
        buf = np.empty((mat.shape[0], chunk))
        for s in range(0, nt, chunk):
            e = min(nt, s + chunk)
            if uniform:
                t0 = t[0] + s * dt
                m0 = mat * np.exp(1j * we * t0)[None, :]
                tr, ti = tab_r[:, : e - s], tab_i[:, : e - s]
            else:
                m0 = mat
                ph = np.exp(1j * np.outer(we, t[s:e]))
                tr, ti = np.ascontiguousarray(ph.real), np.ascontiguousarray(ph.imag)
            # the real part of m0 @ table, summed in one fixed order (no BLAS: its result depends on the thread
            # count and the CPU kernel; shipsim/motion/_kernels.py)
            res = phasor_real_sum(np.ascontiguousarray(m0.real), np.ascontiguousarray(m0.imag), tr, ti,
                                  buf[:, : e - s])
            for k in range(3):
                out[k][rows, s:e] = res[k * nr:(k + 1) * nr]
            if with_elevation:
                elev[s:e] = res[3 * nr]
        return MotionSeries(t, *out, self.enabled, elev, rows_synthesized=int(mat.shape[0]))

    def evaluate_direct(self, t):
        """Reference evaluation at a few times [s] (float64 cos per component): displacement [6, Nt]."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        ph = np.outer(self.omega_e, t)
        out = np.zeros((6, t.size))
        for d in self.enabled:
            i = DOFS.index(d)
            out[i] = np.abs(self.coef[i]) @ np.cos(ph + np.angle(self.coef[i])[:, None])
        return out


def _checked_dofs(dofs):
    """The DOF names of ``dofs`` in DOFS order; ValueError naming ``dofs`` for a string or an unknown name."""
    if isinstance(dofs, str):
        raise ValueError(f"dofs: must be a sequence of DOF names (a subset of {list(DOFS)}), got {short_repr(dofs)}")
    try:
        names = list(dofs)
    except TypeError:
        raise ValueError(f"dofs: must be a sequence of DOF names (a subset of {list(DOFS)}), "
                         f"got {short_repr(dofs)}") from None
    for d in names:
        if not isinstance(d, str) or d not in DOFS:
            raise ValueError(f"dofs: unknown DOF {short_repr(d)}, expected a subset of {list(DOFS)}")
    return tuple(d for d in DOFS if d in names)


def _equal_weight_edges(w, weight, n):
    cw = np.concatenate([[0.0], np.cumsum(0.5 * (weight[1:] + weight[:-1]) * np.diff(w))])
    cw /= cw[-1]
    q = np.linspace(0.0, 1.0, n + 1)
    edges = np.interp(q, cw, w)
    edges[0], edges[-1] = w[0], w[-1]
    return edges


def _bin_integrals(wf, edges, dd):
    """Integrals of the density ``dd`` sampled on ``wf`` over each bin [edges[n], edges[n+1]] (trapezoid, with the
    cumulative integral interpolated at the edges)."""
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (dd[1:] + dd[:-1]) * np.diff(wf))])
    return np.maximum(np.diff(np.interp(edges, wf, cum)), 0.0)


def _solve_in_bins(lo, hi, f, target, n=65):
    """For each bin [lo, hi] a point x with f(x) = target (the first crossing on an n-point grid, refined
    linearly); where f - target keeps its sign in the bin, the grid point nearest to it. Shapes [M]."""
    u = np.linspace(0.0, 1.0, n)
    x = lo[:, None] + (hi - lo)[:, None] * u[None, :]
    g = f(x) - target[:, None]
    cross = np.signbit(g[:, :-1]) != np.signbit(g[:, 1:])
    has = cross.any(axis=1)
    k = np.argmax(cross, axis=1)
    rows = np.arange(lo.size)
    g0, g1 = g[rows, k], g[rows, k + 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        frac = np.where(g0 != g1, g0 / (g0 - g1), 0.0)
    xc = x[rows, k] + np.clip(frac, 0.0, 1.0) * (x[rows, k + 1] - x[rows, k])
    xn = x[rows, np.argmin(np.abs(g), axis=1)]
    return np.where(has, xc, xn)


def synthesize_motion(spectrum, rao, speed, chi0, *, dofs=DOFS, num_frequencies=200, spreading="none",
                      spreading_s=10.0, num_directions=15, seed=0, rng=None, band=None, n_fine=20001,
                      direction_nodes=5, jitter=0.1):
    """Build the :class:`MotionModel` for a sea, a ship's RAOs, a speed and a mean encounter angle.

    Bins and frequencies (docs/models.md, "Synthesis"):

    * Bin edges are placed at equal increments of a weight that sums the normalised displacement, rate and
      acceleration spectra (|H|^2 S D, w_e^2 |H|^2 S D, w_e^4 |H|^2 S D) of every DOF and the wave spectrum, so each
      of them is resolved: a tail that carries little displacement but much rate (yaw in quartering seas) gets its
      own narrow bins.
    * A bin's amplitude is exact: A^2 = 2 int_bin |H|^2 S D over the bin's frequencies and directions (directions
      by a ``direction_nodes``-point Gauss-Legendre rule inside each direction bin, so H varies across the bin).
    * A bin's frequency is placed where the encounter frequency squared equals the bin's rate centroid
      int w_e^2 W / int W (W the bin's combined normalised displacement density), so the rate variance
      sum A^2 w_e^2 / 2 equals int w_e^2 |H|^2 S D as well (to the small differences between the DOFs' shapes
      inside one bin), then moved by a random ``jitter`` fraction (uniform in [-jitter, jitter]) of the bin's own
      frequency spread, so records differ between seeds in their frequencies too and never repeat exactly.

    Parameters
    ----------
    spectrum : callable S(omega) [m^2 s/rad] (e.g. :class:`shipsim.sea.WaveSpectrum`)
    rao : callable rao(omega, chi, speed) -> dict DOF -> complex array
    speed : U [m/s] >= 0; chi0 : mean encounter angle [rad] (0 = head seas)
    dofs : enabled DOFs (others are not synthesised)
    num_frequencies : components per direction
    spreading : 'none' (long-crested), 'cos2s' or 'cos2'; spreading_s, num_directions as in
        :func:`shipsim.sea.spreading.direction_bins`
    seed / rng : seed of a numpy PCG64 Generator, or a Generator
    band : (omega_lo, omega_hi) [rad/s]; default from the spectrum's 1e-5 tails
    n_fine : points of the frequency quadrature over the band
    direction_nodes : quadrature nodes per direction bin (short-crested seas)
    jitter : frequency jitter as a fraction of each bin's rms frequency spread (0 = at the rate centroid)
    """
    enabled = _checked_dofs(dofs)
    n = check_count("num_frequencies", num_frequencies)
    speed = check_positive("speed", speed, allow_zero=True)
    # checked here so that the message names this function's parameters, not direction_bins' (s, n)
    if not isinstance(spreading, str) or spreading not in SPREADING_KINDS:
        raise ValueError(f"spreading: unknown spreading kind {short_repr(spreading)}, "
                         f"expected one of {list(SPREADING_KINDS)}")
    if spreading == "cos2s":
        spreading_s = check_positive("spreading_s", spreading_s)
    if spreading != "none":
        check_count("num_directions", num_directions)
    nq = check_count("direction_nodes", direction_nodes)
    try:
        jit_frac = float(jitter)
    except (TypeError, ValueError):
        jit_frac = float("nan")
    if not (0.0 <= jit_frac <= 1.0):
        raise ValueError(f"jitter: must be in [0, 1], got {short_repr(jitter)}")
    jitter = jit_frac
    rng = rng if rng is not None else np.random.default_rng(seed)
    if band is None:
        band = spectrum.frequency_range(1e-5) if hasattr(spectrum, "frequency_range") else (0.05, 6.0)
    lo, hi = band
    wf = np.linspace(lo, hi, int(n_fine))
    sf = spectrum(wf)
    thetas, nodes, nweights = direction_quadrature(chi0, spreading, spreading_s, num_directions, nq)
    jit = rng.random((thetas.size, n))
    phases = rng.uniform(0.0, 2 * np.pi, (thetas.size, n))
    omegas, chis, coefs, wcoefs = [], [], [], []
    for m, th in enumerate(thetas):
        # densities of the direction bin: |H|^2 S D w_e^(2p) summed over the bin's direction nodes, p = 0, 1, 2
        dens = {d: [np.zeros_like(wf) for _ in range(3)] for d in DOFS}
        we2_nodes = []
        for thq, wq in zip(nodes[m], nweights[m]):
            if wq == 0.0:
                continue
            h = rao(wf, thq, speed)
            we2 = encounter_frequency(wf, speed, thq) ** 2
            we2_nodes.append((wq, we2))
            for d in DOFS:
                base = np.abs(h[d]) ** 2 * sf * wq
                dens[d][0] += base
                dens[d][1] += base * we2
                dens[d][2] += base * we2 * we2
        dwm = float(np.sum(nweights[m]))
        dens_wave = sf * dwm
        wave_rate = np.zeros_like(wf)
        for wq, we2 in we2_nodes:
            wave_rate += sf * wq * we2
        # bins depend on every DOF (not only the enabled ones): switching DOFs off leaves the others' series as is
        weight = np.zeros_like(wf)
        totals = {}
        for d in (*DOFS, "wave"):
            series = (dens_wave, wave_rate) if d == "wave" else dens[d]
            totals[d] = [np.trapezoid(dd, wf) for dd in series]
            for dd, tot in zip(series, totals[d]):
                if tot > 0:
                    weight = np.maximum(weight, dd / tot)
        # the envelope (not the sum) of the normalised spectra: a bin then holds at most int(weight) / n of each
        # of them, and so does the encounter frequency (its own term, uniform in w_e) and the band (a floor)
        jac = np.abs(encounter_jacobian(wf, speed, th))
        weight = np.maximum(weight, jac / np.trapezoid(jac, wf))
        # and its relative change, d ln|w_e| (floored near w_e = 0): a bin spans a bounded ratio of w_e, so the
        # responses' rate centroids inside one bin agree
        rel = jac / np.maximum(np.abs(encounter_frequency(wf, speed, th)), _WE_FLOOR)
        weight = np.maximum(weight, rel / np.trapezoid(rel, wf))
        weight += 1e-3 * (weight.mean() if weight.any() else 1.0)
        edges = _equal_weight_edges(wf, weight, n)
        e0, e1 = edges[:-1], edges[1:]
        # the bin's w_e^2 that makes every response's rate variance right in the least-squares sense, each response
        # weighted by its total rate variance: sum_d (V0_d w^2 - V1_d)^2 / T1_d^2 is least at
        # w^2 = sum V0 V1 / T1^2 / sum V0^2 / T1^2 (V0, V1 the bin's displacement and rate integrals)
        num = np.zeros(n)
        den = np.zeros(n)
        w0 = np.zeros(n)
        wm1 = np.zeros(n)
        wm2 = np.zeros(n)
        v0s = {}  # the bins' displacement integrals, reused for the amplitudes below
        for d in (*DOFS, "wave"):
            series = (dens_wave, wave_rate) if d == "wave" else dens[d]
            t0, t1 = totals[d][0], totals[d][1]
            if t0 <= 0 or t1 <= 0:
                continue
            v0 = v0s[d] = _bin_integrals(wf, edges, series[0])
            v1 = _bin_integrals(wf, edges, series[1])
            num += v0 * v1 / t1**2
            den += v0 * v0 / t1**2
            w0 += v0 / t0
            wm1 += _bin_integrals(wf, edges, series[0] * wf) / t0
            wm2 += _bin_integrals(wf, edges, series[0] * wf * wf) / t0
        ok = (den > 0) & (w0 > 0)
        target = num / np.where(ok, den, 1.0)
        w0s = np.where(ok, w0, 1.0)
        mean_w = wm1 / w0s
        spread = np.sqrt(np.maximum(wm2 / w0s - mean_w**2, 0.0))
        centre = _solve_in_bins(e0, e1, lambda x: encounter_frequency(x, speed, th) ** 2, target)
        wn = np.where(ok, centre + jitter * (2.0 * jit[m] - 1.0) * spread, e0 + jit[m] * (e1 - e0))
        wn = np.clip(wn, e0, e1)
        hn = rao(wn, th, speed)
        c = np.zeros((6, n), dtype=complex)
        for d in enabled:
            i = DOFS.index(d)
            v0 = v0s[d] if d in v0s else _bin_integrals(wf, edges, dens[d][0])
            amp = np.sqrt(2.0 * v0)
            c[i] = amp * np.exp(1j * (phases[m] + np.angle(hn[d])))
        omegas.append(wn)
        chis.append(np.full(n, th))
        coefs.append(c)
        vw = v0s["wave"] if "wave" in v0s else _bin_integrals(wf, edges, dens_wave)
        wcoefs.append(np.sqrt(2.0 * vw) * np.exp(1j * phases[m]))
    omega = np.concatenate(omegas)
    chi = np.concatenate(chis)
    coef = np.concatenate(coefs, axis=1)
    var = 0.5 * np.sum(np.abs(coef) ** 2, axis=1)
    we = encounter_frequency(omega, speed, chi)
    return MotionModel(omega, chi, we, coef, np.concatenate(wcoefs), var, enabled, float(speed),
                       info={"band_rad_s": (lo, hi), "num_directions": int(thetas.size),
                             "direction_nodes": int(nodes.shape[1]), "jitter": jitter})


def response_variance(spectrum, rao, speed, chi0, dof, band, n=200001):
    """Independent reference: int |H_dof(w, chi0)|^2 S(w) dw [unit^2] on a uniform grid (long-crested)."""
    w = np.linspace(band[0], band[1], n)
    h = rao(w, chi0, speed)[dof]
    return float(np.trapezoid(np.abs(h) ** 2 * spectrum(w), w))
