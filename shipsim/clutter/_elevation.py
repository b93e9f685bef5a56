"""The numba kernels of :meth:`shipsim.clutter.spectrum.WaveField.elevation_near`'s bounds (imported only when it is
used); the elevation's sum of cosines is :func:`shipsim._trig.elevation_kernel`."""

import math

import numba as nb
import numpy as np


@nb.njit(cache=True)
def velocity_spread(vel):
    """The velocity bounds of :meth:`shipsim.clutter.spectrum.WaveField.elevation_near` in two passes over a
    block's velocities ``vel`` [P, M, 3] [m/s] (numpy twin, which tests it:
    :func:`shipsim.clutter.spectrum.velocity_spread_numpy`): (vbx, vby) the mean horizontal velocity [m/s],
    ``dv`` [M] each point's largest horizontal speed about it [m/s], ``vz`` [M] its largest |vertical velocity|
    [m/s]. Rows in memory order; squared speeds compared, one square root per point."""
    npul, m = vel.shape[0], vel.shape[1]
    sx = 0.0
    sy = 0.0
    for p in range(npul):
        for j in range(m):
            sx += vel[p, j, 0]
            sy += vel[p, j, 1]
    vbx = sx / (npul * m)
    vby = sy / (npul * m)
    d2 = np.zeros(m)
    vz = np.zeros(m)
    for p in range(npul):
        for j in range(m):
            ex = vel[p, j, 0] - vbx
            ey = vel[p, j, 1] - vby
            e2 = ex * ex + ey * ey
            if e2 > d2[j] or e2 != e2:  # a NaN propagates and stays, as in numpy's max
                d2[j] = e2
            az = abs(vel[p, j, 2])
            if az > vz[j] or az != az:
                vz[j] = az
    return vbx, vby, np.sqrt(d2), vz


@nb.njit(cache=True)
def acceleration_bounds(vel, sel, dt):
    """(largest horizontal acceleration [m/s^2], largest horizontal jerk [m/s^3]) over the points ``sel`` [S] of
    ``vel`` [P, M, 3] [m/s], from the velocities' first and second differences at the pulse spacing ``dt`` [s]
    (numpy twin, which tests it: :func:`shipsim.clutter.spectrum.acceleration_bounds_numpy`). Rows in memory
    order; squared magnitudes compared, one square root each."""
    npul = vel.shape[0]
    a2 = 0.0
    j2 = 0.0
    for p in range(npul - 1):
        for s in range(sel.size):
            j = sel[s]
            ax = (vel[p + 1, j, 0] - vel[p, j, 0]) / dt
            ay = (vel[p + 1, j, 1] - vel[p, j, 1]) / dt
            q = ax * ax + ay * ay
            if q > a2 or q != q:  # a NaN propagates and stays, as in numpy's max
                a2 = q
            if p + 2 < npul:
                bx = ((vel[p + 2, j, 0] - vel[p + 1, j, 0]) / dt - ax) / dt
                by = ((vel[p + 2, j, 1] - vel[p + 1, j, 1]) / dt - ay) / dt
                q = bx * bx + by * by
                if q > j2 or q != q:
                    j2 = q
    return math.sqrt(a2), math.sqrt(j2)
