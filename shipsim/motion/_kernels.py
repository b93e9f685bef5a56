"""numba kernel of :mod:`shipsim.motion.synthesis`; imported only when a motion series is first synthesised
(``import shipsim`` does not import numba).

The phasor sum of the synthesis was a complex matrix product (``mat @ table``, BLAS ``zgemm``). BLAS splits and
blocks a product by its thread count and CPU kernel, so the same run gave different last bits of the motion with
one and two OpenBLAS threads (issue 21, section 1). This kernel sums the components in one fixed order, ascending
component index, for every output sample: each sample is computed by one thread with the same IEEE operations
whatever the numba thread count (threads take whole blocks of samples), and no BLAS is called. Module level, like
:mod:`shipsim.radar._kernels`, so that numba's on-disk cache hits in a new process. No fastmath: no fused or
reordered operations.
"""

from __future__ import annotations

import numba as nb

#: samples per block: a thread's accumulator block [rows, _BLOCK] float64 stays in the L1/L2 cache
_BLOCK = 256


@nb.njit(cache=True, fastmath=False, parallel=True)
def phasor_real_sum(ar, ai, tr, ti, out):
    """``out[r, j] = sum_n (ar[r, n] tr[n, j] - ai[r, n] ti[n, j])``, n ascending: the real part of the complex
    product ``(ar + i ai) @ (tr + i ti)``, written into ``out`` [R, T] and returned.

    ``ar``, ``ai`` [R, N] (amplitude rows, real and imaginary parts); ``tr``, ``ti`` [N, T] (phasor table, real and
    imaginary parts). Units are the caller's (:meth:`shipsim.motion.synthesis.MotionModel.synthesize`)."""
    nr, nc = ar.shape
    nt = tr.shape[1]
    nblk = (nt + _BLOCK - 1) // _BLOCK
    for b in nb.prange(nblk):
        j0 = b * _BLOCK
        j1 = min(nt, j0 + _BLOCK)
        for r in range(nr):
            for j in range(j0, j1):
                out[r, j] = 0.0
        for n in range(nc):
            for r in range(nr):
                a = ar[r, n]
                c = ai[r, n]
                for j in range(j0, j1):
                    out[r, j] += a * tr[n, j] - c * ti[n, j]
    return out


def real_matmul(a, b):
    """Re(a @ b) [R, T] for complex ``a`` [R, N] and ``b`` [N, T], summed over N in ascending order by
    :func:`phasor_real_sum`: bit-identical whatever the BLAS or numba thread count (a BLAS product is not)."""
    import numpy as np

    a = np.asarray(a, dtype=complex)
    b = np.asarray(b, dtype=complex)
    out = np.empty((a.shape[0], b.shape[1]))
    return phasor_real_sum(np.ascontiguousarray(a.real), np.ascontiguousarray(a.imag), np.ascontiguousarray(b.real),
                           np.ascontiguousarray(b.imag), out)
