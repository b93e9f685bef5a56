"""The numba kernel of :meth:`shipsim.clutter.spectrum.WaveField.elevation` (imported only when it is used)."""

import math

import numba as nb


@nb.njit(cache=True, parallel=True)
def elevation_kernel(t, x, y, omega, kx, ky, amp, phase, out):
    """out[p, m] = sum_n amp[n] cos(omega[n] t[p] - kx[n] x[p, m] - ky[n] y[p, m] + phase[n]) [m]: ``t`` [P] [s],
    ``x``, ``y`` [P, M] [m] relative to the phase reference, ``kx``, ``ky`` [N] [rad/m], ``omega`` [N] [rad/s]; each
    output summed over n by the same compiled loop (threads split the pulses only: the same bits whatever the
    thread count). No fastmath: with it a fresh compile and numba's cached copy gave different last bits (as the
    echo kernel did, shipsim/radar/_kernels.py), so the first run after an install differed from later ones."""
    for p in nb.prange(x.shape[0]):
        for m in range(x.shape[1]):
            s = 0.0
            for n in range(omega.size):
                s += amp[n] * math.cos(omega[n] * t[p] - kx[n] * x[p, m] - ky[n] * y[p, m] + phase[n])
            out[p, m] = s
    return out
