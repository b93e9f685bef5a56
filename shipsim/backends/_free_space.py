"""The numba kernel of :func:`shipsim.backends.free_space.free_space_paths` (imported only when it is used;
``import shipsim`` does not import numba). Its numpy twin, which tests it, is
:func:`shipsim.backends.free_space.free_space_paths_numpy`. Module level, no fastmath (see
shipsim/radar/_kernels.py)."""

import math

import numba as nb


@nb.njit(cache=True, parallel=True)
def direct_paths(pos, vel, radar, sqrt_rcs, wavelength, length, gain, doppler):
    """Each point's direct monostatic path in one pass: ``length`` = 2 R [m], ``gain`` = lambda sqrt(sigma) /
    ((4 pi)^1.5 R^2) (complex, zero phase), ``doppler`` = -(2 / lambda) dR/dt [Hz], each [P, N], written; ``pos``
    [m], ``vel`` [m/s] [P, N, 3]; ``radar`` [3] [m]; ``sqrt_rcs`` [N] [m]; ``wavelength`` [m]. The same formula
    as the twin, element by element; threads split the pulses (the same bits whatever their number)."""
    k = (4 * math.pi) ** 1.5
    for p in nb.prange(pos.shape[0]):
        for n in range(pos.shape[1]):
            dx = pos[p, n, 0] - radar[0]
            dy = pos[p, n, 1] - radar[1]
            dz = pos[p, n, 2] - radar[2]
            r = math.sqrt(dx * dx + dy * dy + dz * dz)
            rdot = (dx * vel[p, n, 0] + dy * vel[p, n, 1] + dz * vel[p, n, 2]) / r
            length[p, n] = 2.0 * r
            gain[p, n] = wavelength * sqrt_rcs[n] / (k * r * r)
            doppler[p, n] = -2.0 * rdot / wavelength
    return length, gain, doppler
