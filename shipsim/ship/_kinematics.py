"""The numba kernel of :func:`shipsim.ship.kinematics.scatterer_states` (imported only when it is used;
``import shipsim`` does not import numba). Its numpy twins, which test it bit for bit, are
:func:`shipsim.ship.kinematics._rotate` and :func:`shipsim.ship.kinematics._cross`. Module level, no fastmath: the
same IEEE operations in the same order as the twins (see shipsim/radar/_kernels.py)."""

import numba as nb


@nb.njit(cache=True, parallel=True)
def states_kernel(R, b, ref, vref, w, pos, vel):
    """pos[t, n] = ref[t] + R[t] b[n]; vel[t, n] = vref[t] + w[t] x (R[t] b[n]) [m], [m/s]: ``R`` [T, 3, 3],
    ``b`` [N, 3] [m] body points, ``ref`` [T, 3] [m], ``vref`` [T, 3] [m/s], ``w`` [T, 3] [rad/s]; ``pos``, ``vel``
    [T, N, 3] written. Each row of R b as (R_i0 b_0 + R_i1 b_1) + R_i2 b_2 and each cross product component as a
    difference of two products, as the numpy twins do. Threads split the times only: the same bits whatever
    their number."""
    for t in nb.prange(R.shape[0]):
        wx, wy, wz = w[t, 0], w[t, 1], w[t, 2]
        for n in range(b.shape[0]):
            x = R[t, 0, 0] * b[n, 0] + R[t, 0, 1] * b[n, 1] + R[t, 0, 2] * b[n, 2]
            y = R[t, 1, 0] * b[n, 0] + R[t, 1, 1] * b[n, 1] + R[t, 1, 2] * b[n, 2]
            z = R[t, 2, 0] * b[n, 0] + R[t, 2, 1] * b[n, 1] + R[t, 2, 2] * b[n, 2]
            pos[t, n, 0] = ref[t, 0] + x
            pos[t, n, 1] = ref[t, 1] + y
            pos[t, n, 2] = ref[t, 2] + z
            vel[t, n, 0] = vref[t, 0] + (wy * z - wz * y)
            vel[t, n, 1] = vref[t, 1] + (wz * x - wx * z)
            vel[t, n, 2] = vref[t, 2] + (wx * y - wy * x)
    return pos, vel
