"""The numba kernels of :meth:`shipsim.clutter.spectrum.WaveField.elevation` (imported only when it is used).

The elevation is a sum of about 200 cosines per point and pulse, and libm's ``cos`` is a scalar call (about
17 ns a term here), so the sum cost most of a run's waterline. :func:`cos_reduced` is the cosine as an
inlinable polynomial that LLVM vectorizes: the phase reduced by the nearest multiple of pi/2 (Cody-Waite, pi/2
in two parts), then the Taylor series of cos or sin on [-pi/4, pi/4] to the term below 1e-17, with the
quadrant's sign. It is within 2.2e-16 of ``numpy.cos`` (tested) for |phase| <= :data:`PHASE_MAX`; the elevation
uses libm beyond that. No fastmath anywhere: the same IEEE operations in the same order in every lane and in the
scalar tail, so the bits do not depend on the thread count, the vector width or numba's cache.
"""

import math
from fractions import Fraction

import numba as nb
import numpy as np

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
def cos_reduced(x):
    """cos(``x``) for |x| <= :data:`PHASE_MAX` [rad], within 2.2e-16 of libm's (no branch: vectorizable)."""
    q = math.floor(x * _TWO_OVER_PI + 0.5)  # the nearest quadrant
    r = (x - q * _P1) - q * _P2  # x - q pi/2, |r| <= pi/4 (to rounding)
    z = r * r
    c = 1.0 + z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * (_C6 + z * (_C7 + z * _C8)))))))
    s = r + r * z * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * (_S6 + z * (_S7 + z * _S8)))))))
    # cos(r + q pi/2) = cos r, -sin r, -cos r, sin r for q = 0, 1, 2, 3 (mod 4)
    odd = q - 2.0 * math.floor(q * 0.5)
    v = s if odd != 0.0 else c
    h = math.floor((q + 1.0) * 0.5)
    neg = h - 2.0 * math.floor(h * 0.5)
    return v * (1.0 - 2.0 * neg)


@nb.njit(cache=True)
def cos_array(x, out):
    """``out[i] = cos_reduced(x[i])``: the cosine on its own, for its test against numpy."""
    for i in range(x.size):
        out[i] = cos_reduced(x[i])
    return out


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



@nb.njit(cache=True)
def velocity_spread(vel):
    """The velocity bounds of :meth:`shipsim.clutter.spectrum.WaveField.elevation_near` in two passes over a
    block's velocities ``vel`` [P, M, 3] [m/s] (numpy twin, which tests it:
    :func:`shipsim.clutter.spectrum.velocity_spread_numpy`): (vbx, vby) the mean horizontal velocity [m/s],
    ``dv`` [M] each point's largest horizontal speed about it [m/s], ``vz`` [M] its largest |vertical velocity|
    [m/s]."""
    npul, m = vel.shape[0], vel.shape[1]
    sx = 0.0
    sy = 0.0
    for p in range(npul):
        for j in range(m):
            sx += vel[p, j, 0]
            sy += vel[p, j, 1]
    vbx = sx / (npul * m)
    vby = sy / (npul * m)
    dv = np.zeros(m)
    vz = np.zeros(m)
    for p in range(npul):
        for j in range(m):
            dv[j] = max(dv[j], math.hypot(vel[p, j, 0] - vbx, vel[p, j, 1] - vby))
            vz[j] = max(vz[j], abs(vel[p, j, 2]))
    return vbx, vby, dv, vz


@nb.njit(cache=True)
def acceleration_bounds(vel, sel, dt):
    """(largest horizontal acceleration [m/s^2], largest horizontal jerk [m/s^3]) over the points ``sel`` [S] of
    ``vel`` [P, M, 3] [m/s], from the velocities' first and second differences at the pulse spacing ``dt`` [s]
    (numpy twin, which tests it: :func:`shipsim.clutter.spectrum.acceleration_bounds_numpy`)."""
    npul = vel.shape[0]
    acc = 0.0
    jerk = 0.0
    for s in range(sel.size):
        j = sel[s]
        for p in range(npul - 1):
            ax = (vel[p + 1, j, 0] - vel[p, j, 0]) / dt
            ay = (vel[p + 1, j, 1] - vel[p, j, 1]) / dt
            acc = max(acc, math.hypot(ax, ay))
            if p + 2 < npul:
                bx = (vel[p + 2, j, 0] - vel[p + 1, j, 0]) / dt
                by = (vel[p + 2, j, 1] - vel[p + 1, j, 1]) / dt
                jerk = max(jerk, math.hypot((bx - ax) / dt, (by - ay) / dt))
    return acc, jerk
