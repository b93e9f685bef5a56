"""A block's path table from its traced pulses: the columns, interpolation between traces, float64 lengths, and
the analytic flat-sea columns with their legs ray-cast against the scene's other shapes.

Columns: the four flat-sea kinds of every point first (column = kind * N + scatterer, kinds as
:data:`shipsim.paths.PATH_KINDS`), then one column per further (point, bounce surfaces) key that any trace of the
block found (:mod:`shipsim.backends.sionna.decode`), in sorted key order. Between traces the path set and gains
come from the bracketing traces (gains interpolated linearly) and every pulse's lengths and Doppler are exact
float64 values from its own point positions and the traced virtual sources (``length_mode='float64'``), or
Sionna's float32 c*tau of the trace (``'float32'``, every pulse traced).
"""

from __future__ import annotations

import numpy as np

from ...paths import PathTable
from ..base import SeaSurface
from .decode import SCENE_KIND


def sea_legs_clear(occluders, radar_position, pos):
    """Whether the flat-sea legs of every point are clear of the shapes of ``occluders`` (a Mitsuba scene of the
    scene's shapes besides the ship and the sea, :func:`shipsim.rt.mesh.ray_scene`, or None: all clear; not the
    target's own hull, as Sionna's line of sight): (point-radar [P, N] bool, radar-sea-point [P, N] bool, rays
    cast), from ray casts along the legs radar -> specular sea point -> point and point -> radar. ``pos``
    [P, N, 3] [m]."""
    npul, n = pos.shape[:2]
    if occluders is None:
        one = np.ones((npul, n), bool)
        return one, one, 0
    from ...rt.mesh import ray_test

    rp = np.asarray(radar_position, np.float64)
    S = SeaSurface.specular_point(rp, pos)
    P = pos.reshape(-1, 3)
    S = S.reshape(-1, 3)
    R0 = np.broadcast_to(rp, P.shape)
    orig = np.concatenate([P, R0, S])
    end = np.concatenate([R0, S, P])
    d = end - orig
    ln = np.linalg.norm(d, axis=1)
    d = d / np.maximum(ln, 1e-12)[:, None]
    hit = ray_test(occluders, orig, d, ln).reshape(3, npul, n)
    return ~hit[0], ~(hit[1] | hit[2]), int(orig.shape[0])


def assemble(t, pos, vel, traced, rows, radar_position, wavelength, length_mode="float64", flat_sea=None):
    """The block's :class:`shipsim.paths.PathTable` [P, num_paths] and its column keys (module docstring).

    ``t`` [P] [s]; ``pos`` [P, N, 3] [m] and ``vel`` [P, N, 3] [m/s]: the points, earth frame; ``traced`` [T]
    int: the traced pulses (ascending, at least one); ``rows`` {pulse: :func:`shipsim.backends.sionna.decode.
    columns` of its trace}; ``radar_position`` [3] [m]; ``wavelength`` [m]; ``length_mode`` 'float64' or
    'float32'; ``flat_sea``: None, or (image-method PathTable of the block [P, 4 N], point-radar leg clear
    [P, N] bool, radar-sea-point leg clear [P, N] bool) for the analytic flat-sea columns (:func:`sea_legs_clear`).
    Gains without the aspect lobe and the below-sea mask (:func:`shipsim.backends.base.apply_rules`)."""
    npul, n = pos.shape[0], pos.shape[1]
    # the block's columns: the four flat-sea kinds of every point, then every other surface path any trace saw
    extra = sorted({key for r in rows.values() for key in r if key[0] == SCENE_KIND})
    keys = [(kd, i) for kd in range(4) for i in range(n)] + extra
    col_of = {key: c for c, key in enumerate(keys)}
    ncol = len(keys)
    colscat = np.array([key[1] for key in keys], np.int64)
    colkind = np.array([key[0] for key in keys], np.int64)
    rp = np.asarray(radar_position, np.float64)
    T = traced.size
    GT = np.zeros((T, ncol), complex)
    VINT = np.broadcast_to(rp, (T, ncol, 3)).copy()
    VOUTT = VINT.copy()
    L32T = np.zeros((T, ncol))
    for it, p in enumerate(traced):
        for key, (g_, vi, vo, l32) in rows[p].items():
            c = col_of[key]
            GT[it, c], VINT[it, c], VOUTT[it, c], L32T[it, c] = g_, vi, vo, l32
    # every pulse: the bracketing traces' gains interpolated linearly, lengths and Doppler from the previous
    # trace's virtual sources and the pulse's own float64 point positions
    j = np.searchsorted(traced, np.arange(npul), side="right") - 1
    a = traced[np.clip(j, 0, traced.size - 1)]
    b = traced[np.clip(j + 1, 0, traced.size - 1)]
    b = np.where(a == np.arange(npul), a, b)
    w = np.where(b > a, (np.arange(npul) - a) / np.maximum(b - a, 1), 0.0)
    ia = np.searchsorted(traced, a)
    ib = np.searchsorted(traced, b)
    ga, gb = GT[ia], GT[ib]
    # a path seen by either bracketing trace exists in between (unless its point is under water, below);
    # geometry from whichever trace saw it, the previous one first
    both = (ga != 0) & (gb != 0)
    G = np.where(both, (1 - w[:, None]) * ga + w[:, None] * gb, np.where(ga != 0, ga, gb))
    use_b = (ga == 0) & (gb != 0)
    vin = np.where(use_b[..., None], VINT[ib], VINT[ia])
    vout = np.where(use_b[..., None], VOUTT[ib], VOUTT[ia])
    PC = pos[:, colscat]  # [P, C, 3]
    VC = vel[:, colscat]
    din = PC - vin
    dout = PC - vout
    rin = np.linalg.norm(din, axis=2)
    rout = np.linalg.norm(dout, axis=2)
    L = np.where(use_b, L32T[ib], L32T[ia]) if length_mode == "float32" else rin + rout
    Dp = -np.einsum("pmi,pmi->pm", din / rin[..., None] + dout / rout[..., None], VC) / wavelength
    if flat_sea is not None:  # the flat-sea columns: the image method's geometry and gains, legs ray-cast
        im, vis_d, vis_s = flat_sea
        sl = slice(n, 4 * n)
        mask = np.concatenate([vis_d & vis_s, vis_d & vis_s, vis_s], axis=1)
        G[:, sl] = np.where(mask, im.gain[:, sl], 0.0)
        L[:, sl] = im.length[:, sl]
        Dp[:, sl] = im.doppler[:, sl]
        img = SeaSurface.image(rp)
        for kd, (si, so) in {1: (img, rp), 2: (rp, img), 3: (img, img)}.items():
            vin[:, kd * n:(kd + 1) * n] = si
            vout[:, kd * n:(kd + 1) * n] = so
    Dp[G == 0] = np.nan
    return PathTable(np.asarray(t), L, G, Dp, colscat, colkind,
                     info={"traced": int(traced.size), "scene_paths": len(extra)}, source_in=vin,
                     source_out=vout), keys
