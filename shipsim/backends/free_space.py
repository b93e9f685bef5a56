"""Free-space point scatterers: one direct two-way path per scatterer (the paper's model)."""

from __future__ import annotations

import math

import numpy as np

from ..paths import PathTable
from .base import Backend


def free_space_paths(t, positions, velocities, rcs, radar_position, wavelength):
    """Direct monostatic paths.

    ``t`` [s] shape [P]; ``positions``, ``velocities`` earth-frame [m], [m/s] shape [P, N, 3]; ``rcs`` [m^2] shape
    [N]; ``radar_position`` [m] shape [3]; ``wavelength`` [m]. Returns a :class:`PathTable` with
    length = 2 R (float64 exact distances), gain = lambda sqrt(sigma) / ((4 pi)^1.5 R^2) (so |gain|^2 is the radar
    equation's P_r / P_t for unit antenna gains), doppler = -(2 / lambda) dR/dt. No sea mask here: the shared
    rules (:func:`shipsim.backends.base.apply_rules`) remove points below the sea. One compiled pass
    (:func:`shipsim.backends._free_space.direct_paths`; its twin :func:`free_space_paths_numpy`).
    """
    from ._free_space import direct_paths

    pos = np.ascontiguousarray(positions, dtype=float)
    vel = np.ascontiguousarray(velocities, dtype=float)
    if pos.ndim != 3 or pos.shape[2] != 3 or vel.shape != pos.shape:
        raise ValueError(f"free_space_paths: positions and velocities must be [P, N, 3] alike; got {pos.shape} and "
                         f"{vel.shape}")
    shape = pos.shape[:2]
    # the kernel reads one value per point: rcs broadcast to [N] as numpy would (a wrong length raises here)
    sqrt_rcs = np.ascontiguousarray(np.broadcast_to(np.sqrt(np.asarray(rcs, dtype=float)), (shape[1],)))
    radar = np.ascontiguousarray(np.broadcast_to(np.asarray(radar_position, dtype=float), (3,)))
    length, gain, doppler = direct_paths(pos, vel, radar, sqrt_rcs, float(wavelength), np.empty(shape),
                                         np.empty(shape, complex), np.empty(shape))
    n = pos.shape[1]
    return PathTable(np.asarray(t), length, gain, doppler, np.arange(n), np.zeros(n, dtype=int))


def free_space_paths_numpy(t, positions, velocities, rcs, radar_position, wavelength):
    """(numpy twin of :func:`shipsim.backends._free_space.direct_paths`, which tests it) :func:`free_space_paths`
    in array operations."""
    d = positions - np.asarray(radar_position, dtype=float)[None, None, :]
    r = np.sqrt(np.einsum("pni,pni->pn", d, d))
    rdot = np.einsum("pni,pni->pn", d, velocities) / r
    gain = wavelength * np.sqrt(np.asarray(rcs, dtype=float))[None, :] / ((4 * math.pi) ** 1.5 * r * r)
    n = positions.shape[1]
    return PathTable(np.asarray(t), 2.0 * r, gain.astype(complex), -2.0 * rdot / wavelength,
                     np.arange(n), np.zeros(n, dtype=int))


def path_gain(amplitude, wavelength, r_in, r_out):
    """The radar equation as a path gain: lambda S / ((4 pi)^1.5 r_in r_out) for a scattering amplitude ``S``
    (|S|^2 = sigma [m^2], complex allowed) and leg lengths ``r_in``, ``r_out`` [m] (the form of
    :func:`free_space_paths`, whose S is sqrt(sigma) and r_in = r_out = R)."""
    return wavelength * amplitude / ((4 * math.pi) ** 1.5 * r_in * r_out)


def far_field_range(positions, reference, radar_position):
    """Far-field range of eq. 10: R_ref + (r - p_ref) . u_ref [m] shape [P, N], with u_ref the unit line of sight
    to the reference point. Agrees with the exact range to second order: error <= |r - p_ref|^2 / (2 R_ref)."""
    d0 = reference - np.asarray(radar_position, dtype=float)[None, :]
    r0 = np.linalg.norm(d0, axis=1)
    u = d0 / r0[:, None]
    return r0[:, None] + np.einsum("pni,pi->pn", positions - reference[:, None, :], u)


class FreeSpaceBackend(Backend):
    """Direct paths only (:func:`free_space_paths`)."""

    name = "free_space"
    description = "direct radar-point-radar paths of the point scatterers (the paper's model)"

    def __init__(self, context):
        super().__init__(context)
        self.radar = context.radar
        self.rcs = context.scatterers.rcs

    def paths(self, block):
        return free_space_paths(block.t, block.positions, block.velocities, self.rcs, self.radar.position,
                                self.radar.wavelength)
