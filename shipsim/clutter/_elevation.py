"""The numba kernel of :meth:`shipsim.clutter.spectrum.WaveField.elevation` (imported only when it is used)."""

import math

import numba as nb


@nb.njit(cache=True, parallel=True, fastmath=True)
def elevation_kernel(t, x, y, omega, kx, ky, amp, phase, out):
    """out[p, m] = sum_n amp[n] cos(omega[n] t[p] - kx[n] x[p, m] - ky[n] y[p, m] + phase[n]) [m]: ``t`` [P] [s],
    ``x``, ``y`` [P, M] [m] relative to the phase reference, ``kx``, ``ky`` [N] [rad/m], ``omega`` [N] [rad/s]; each
    output summed over n by the same compiled loop (threads split the pulses only: the same bits whatever the
    thread count; fastmath lets the compiler vectorise the cosines, 1.7x)."""
    for p in nb.prange(x.shape[0]):
        for m in range(x.shape[1]):
            s = 0.0
            for n in range(omega.size):
                s += amp[n] * math.cos(omega[n] * t[p] - kx[n] * x[p, m] - ky[n] * y[p, m] + phase[n])
            out[p, m] = s
    return out
