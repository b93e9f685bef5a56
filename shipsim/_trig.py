"""A cosine and sine that LLVM vectorizes, and the numba kernels whose work is trigonometry: the sums of cosines of
the waterline's wave elevation (:meth:`shipsim.clutter.spectrum.WaveField.elevation`) and the phasor table of the
motion synthesis (:meth:`shipsim.motion.synthesis.MotionModel.synthesize`). Imported only when one is used
(``import shipsim`` does not import numba). The kernels live beside the inlined cosine on purpose: numba's cache
is keyed on the source file of each kernel, so a kernel in another file would keep a stale copy of it.

libm's ``cos`` is a scalar call (about 17 ns a term here), so a sum of cosines over points and components runs at
the speed of the call. :func:`sincos_reduced` reduces the phase by the nearest multiple of pi/2 (Cody-Waite, pi/2
in two parts), evaluates the Taylor series of cos and sin on [-pi/4, pi/4] to the term below 1e-17, and picks
the quadrant's pair with selects, not branches, so a loop over independent phases runs in vector lanes (about
2 ns a cosine). Within 2.2e-16 of libm's (tests/test_waterline.py) for |phase| <= :data:`PHASE_MAX`; callers
use libm beyond. No fastmath: the same IEEE operations in the same order in every lane and in the scalar tail,
so the bits depend neither on the thread count, nor on the vector width, nor on numba's cache.
"""

import math
from fractions import Fraction

import numba as nb

#: pi/2 to 110 digits (the reduction's constant in two parts needs more than float64's 53 bits)
_HALF_PI = Fraction("3.14159265358979323846264338327950288419716939937510582097494459230781640628620899862803482534"
                    "211706798214808651") / 2
#: pi/2 = _P1 + _P2 + O(2^-84): _P1 has 30 significant bits, so q _P1 is exact for |q| < 2^23
_P1 = math.ldexp(math.floor(math.ldexp(float(_HALF_PI), 29)), -29)
_P2 = float(_HALF_PI - Fraction(_P1))
_TWO_OVER_PI = float(1 / _HALF_PI)
#: largest |phase| [rad] for :func:`cos_reduced`: the quadrant count stays below 2^22, so q _P1 is exact and the
#: reduction's error (rounding of q _P2, the missing tail of pi/2) is below 1e-18
PHASE_MAX = 6.0e6
# Taylor coefficients: (-1)^k / (2k)! for cos (r^2 .. r^16), (-1)^k / (2k + 1)! for sin (r^3 .. r^17); on
# [-pi/4, pi/4] the first omitted terms are 2e-18 and 8e-20
_C1, _C2, _C3, _C4, _C5, _C6, _C7, _C8 = (float(Fraction((-1) ** k, math.factorial(2 * k))) for k in range(1, 9))
_S1, _S2, _S3, _S4, _S5, _S6, _S7, _S8 = (float(Fraction((-1) ** k, math.factorial(2 * k + 1))) for k in range(1, 9))


@nb.njit(cache=True, inline="always")
def sincos_reduced(x):
    """(cos ``x``, sin ``x``) for |x| <= :data:`PHASE_MAX` [rad], each within 2.2e-16 of libm's (no branch:
    vectorizable). NaN gives NaN; outside the domain (|x| > PHASE_MAX, infinities) the result is not a cosine
    (callers check the domain first and use libm there); sin(-0.0) is +0.0."""
    q = math.floor(x * _TWO_OVER_PI + 0.5)  # the nearest quadrant
    r = (x - q * _P1) - q * _P2  # x - q pi/2, |r| <= pi/4 (to rounding)
    z = r * r
    c = 1.0 + z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * (_C6 + z * (_C7 + z * _C8)))))))
    s = r + r * z * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * (_S6 + z * (_S7 + z * _S8)))))))
    # (cos, sin)(r + q pi/2) = (c, s), (-s, c), (-c, -s), (s, -c) for q = 0, 1, 2, 3 (mod 4)
    odd = q - 2.0 * math.floor(q * 0.5)
    h = math.floor((q + 1.0) * 0.5)  # cos is negative for q = 1, 2
    cneg = h - 2.0 * math.floor(h * 0.5)
    g = math.floor(q * 0.5)  # sin is negative for q = 2, 3
    sneg = g - 2.0 * math.floor(g * 0.5)
    cv = s if odd != 0.0 else c
    sv = c if odd != 0.0 else s
    return cv * (1.0 - 2.0 * cneg), sv * (1.0 - 2.0 * sneg)


@nb.njit(cache=True, inline="always")
def cos_reduced(x):
    """cos(``x``) for |x| <= :data:`PHASE_MAX` [rad] (:func:`sincos_reduced`)."""
    return sincos_reduced(x)[0]


@nb.njit(cache=True)
def sincos_array(x, cos_out, sin_out):
    """``cos_out[i], sin_out[i] = sincos_reduced(x[i])``: the pair on its own, for its test against numpy."""
    for i in range(x.size):
        cos_out[i], sin_out[i] = sincos_reduced(x[i])
    return cos_out, sin_out




@nb.njit(cache=True, parallel=True)
def elevation_kernel(t, x, y, omega, kx, ky, amp, phase, out):
    """out[p, m] = sum_n amp[n] cos(omega[n] t[p] - kx[n] x[p, m] - ky[n] y[p, m] + phase[n]) [m]: ``t`` [P] [s],
    ``x``, ``y`` [P, M] [m] relative to the phase reference, ``kx``, ``ky`` [N] [rad/m], ``omega`` [N] [rad/s];
    every |phase| within :data:`PHASE_MAX` (the caller checks). Each output is summed over n in ascending order
    (the inner loop runs over the points of one pulse, independent lanes); threads split the pulses only: the
    same bits whatever the thread count. No fastmath: with it a fresh compile and numba's cached copy gave
    different last bits (as the echo kernel did, shipsim/radar/_kernels.py), so the first run after an install
    differed from later ones."""
    npts = x.shape[1]
    for p in nb.prange(x.shape[0]):
        row = out[p]
        xr = x[p]
        yr = y[p]
        for m in range(npts):
            row[m] = 0.0
        for n in range(omega.size):
            w = omega[n] * t[p]
            a = amp[n]
            kxn = kx[n]
            kyn = ky[n]
            ph = phase[n]
            for m in range(npts):
                row[m] += a * cos_reduced(w - kxn * xr[m] - kyn * yr[m] + ph)
    return out


@nb.njit(cache=True, parallel=True)
def elevation_kernel_libm(t, x, y, omega, kx, ky, amp, phase, out):
    """:func:`elevation_kernel` with libm's cosine, for phases beyond :data:`PHASE_MAX` (a run of days, or
    points far from the phase reference)."""
    for p in nb.prange(x.shape[0]):
        for m in range(x.shape[1]):
            s = 0.0
            for n in range(omega.size):
                s += amp[n] * math.cos(omega[n] * t[p] - kx[n] * x[p, m] - ky[n] * y[p, m] + phase[n])
            out[p, m] = s
    return out


@nb.njit(cache=True, parallel=True)
def phasor_table(omega, dt, n, tr, ti):
    """``tr[j, k] + i ti[j, k] = exp(i omega[j] (k dt))`` for k = 0 .. ``n`` - 1: the phasor table of a uniform
    time grid, written into ``tr``, ``ti`` [J, n] and returned; ``omega`` [J] [rad/s], ``dt`` [s]; every
    |omega| (n - 1) dt within :data:`PHASE_MAX` (the caller checks). The phase is formed as numpy's
    ``np.outer(omega, np.arange(n) * dt)``; each element is independent (the same bits whatever the thread
    count)."""
    for j in nb.prange(omega.size):
        w = omega[j]
        for k in range(n):
            c, s = sincos_reduced(w * (k * dt))
            tr[j, k] = c
            ti[j, k] = s
    return tr, ti
