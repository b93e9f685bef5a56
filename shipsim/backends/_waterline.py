"""The numba kernel of :func:`shipsim.backends.base.waterline_factor` (imported only when it is used; ``import
shipsim`` does not import numba, and a run need not import scipy.special). Its twin, which tests it, is
scipy.special.erfc in tests/test_waterline.py. No fastmath (see shipsim/radar/_kernels.py)."""

import math

import numba as nb


@nb.njit(cache=True)
def phi_kernel(h, sigma, out):
    """out[i] = 0 where h[i] < -8 sigma, else Phi(h[i] / sigma) = erfc(-h[i] / (sigma sqrt 2)) / 2 (1-D arrays,
    ``h`` [m], ``sigma`` [m] > 0)."""
    s = sigma * math.sqrt(2.0)
    lo = -8.0 * sigma
    for i in range(h.size):
        x = h[i]
        out[i] = 0.0 if x < lo else 0.5 * math.erfc(-x / s)
    return out
