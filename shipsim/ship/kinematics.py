"""Rigid-body kinematics of the scatterers (paper eq. 8-9; frames and Euler order in docs/conventions.md)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def rotation_matrices(roll, pitch, yaw):
    """Body-to-earth rotations R = Rz(yaw) Ry(pitch) Rx(roll), active, shape [Nt, 3, 3]. Angles [rad] shape [Nt]."""
    cr, sr = np.cos(roll), np.sin(roll)
    cp, sp = np.cos(pitch), np.sin(pitch)
    cy, sy = np.cos(yaw), np.sin(yaw)
    R = np.empty(np.shape(roll) + (3, 3))
    R[..., 0, 0] = cy * cp
    R[..., 0, 1] = cy * sp * sr - sy * cr
    R[..., 0, 2] = cy * sp * cr + sy * sr
    R[..., 1, 0] = sy * cp
    R[..., 1, 1] = sy * sp * sr + cy * cr
    R[..., 1, 2] = sy * sp * cr - cy * sr
    R[..., 2, 0] = -sp
    R[..., 2, 1] = cp * sr
    R[..., 2, 2] = cp * cr
    return R


def angular_velocity(roll, pitch, yaw, droll, dpitch, dyaw):
    """Earth-frame angular velocity [rad/s] shape [Nt, 3] of R = Rz(yaw) Ry(pitch) Rx(roll):
    omega = dyaw e_z + dpitch Rz e_y + droll Rz Ry e_x."""
    cy, sy = np.cos(yaw), np.sin(yaw)
    cp, sp = np.cos(pitch), np.sin(pitch)
    wx = -dpitch * sy + droll * cy * cp
    wy = dpitch * cy + droll * sy * cp
    wz = dyaw - droll * sp
    return np.stack([wx, wy, wz], axis=-1)


@dataclass(frozen=True)
class ShipTrack:
    """Mean track of the ship's reference point: start ``p0`` [m] (earth), course ``course`` [rad]
    (counter-clockwise from earth +x), speed ``speed`` [m/s]."""

    p0: tuple[float, float, float]
    course: float
    speed: float

    def mean_position(self, t):
        """Reference point on the mean track [m] shape [Nt, 3]."""
        t = np.asarray(t, dtype=float)
        e = np.array([np.cos(self.course), np.sin(self.course), 0.0])
        return np.asarray(self.p0, dtype=float)[None, :] + self.speed * t[:, None] * e[None, :]

    @property
    def velocity(self):
        """Mean-track velocity [m/s] shape [3]."""
        return self.speed * np.array([np.cos(self.course), np.sin(self.course), 0.0])


def _rotate(R, b):
    """(numpy twin of :func:`shipsim.ship._kinematics.states_kernel`, which tests it) R[t] @ b[n] for R [Nt, 3, 3]
    and b [N, 3] -> [Nt, N, 3], written out as elementwise products and sums: the
    same IEEE operations in the same order on every machine and thread count (a BLAS matmul picks its kernel per
    CPU), and twice as quick as einsum here."""
    out = np.empty((R.shape[0], b.shape[0], 3))
    for i in range(3):
        np.add(R[:, i, 0, None] * b[None, :, 0] + R[:, i, 1, None] * b[None, :, 1], R[:, i, 2, None] * b[None, :, 2],
               out=out[..., i])
    return out


def _cross(w, r):
    """(numpy twin of :func:`shipsim.ship._kinematics.states_kernel`) w x r for w [Nt, 3] and r [Nt, N, 3] ->
    [Nt, N, 3] (np.cross's result, without its broadcasting copies)."""
    out = np.empty_like(r)
    x, y, z = r[..., 0], r[..., 1], r[..., 2]
    wx, wy, wz = w[:, 0, None], w[:, 1, None], w[:, 2, None]
    np.subtract(wy * z, wz * y, out=out[..., 0])
    np.subtract(wz * x, wx * z, out=out[..., 1])
    np.subtract(wx * y, wy * x, out=out[..., 2])
    return out


def scatterer_states(track, motion, body_points, sl=slice(None), angular=False):
    """Earth positions and velocities of body points over the motion series.

    ``track``: :class:`ShipTrack`; ``motion``: :class:`shipsim.motion.MotionSeries`; ``body_points`` [N, 3] [m];
    ``sl``: slice of the time samples. Returns (positions [Nt, N, 3] [m], velocities [Nt, N, 3] [m/s],
    reference positions [Nt, 3], reference velocities [Nt, 3], rotations [Nt, 3, 3]), and with ``angular`` the
    earth-frame angular velocities [Nt, 3] [rad/s] as a sixth item.
    """
    t = motion.t[sl]
    d = motion.displacement[:, sl]
    v = motion.velocity[:, sl]
    psi = track.course + d[5]
    R = rotation_matrices(d[3], d[4], psi)
    w = angular_velocity(d[3], d[4], psi, v[3], v[4], v[5])
    c, s = np.cos(track.course), np.sin(track.course)
    ex, ey = np.array([c, s, 0.0]), np.array([-s, c, 0.0])
    ez = np.array([0.0, 0.0, 1.0])
    ref = track.mean_position(t) + d[0][:, None] * ex + d[1][:, None] * ey + d[2][:, None] * ez
    vref = track.velocity[None, :] + v[0][:, None] * ex + v[1][:, None] * ey + v[2][:, None] * ez
    b = np.ascontiguousarray(body_points, dtype=float).reshape(-1, 3)
    from ._kinematics import states_kernel  # = ref + _rotate(R, b), vref + _cross(w, _rotate(R, b)), bit for bit

    pos = np.empty((R.shape[0], b.shape[0], 3))
    vel = np.empty_like(pos)
    states_kernel(np.ascontiguousarray(R), b, np.ascontiguousarray(ref), np.ascontiguousarray(vref),
                  np.ascontiguousarray(w), pos, vel)
    if angular:
        return pos, vel, ref, vref, R, w
    return pos, vel, ref, vref, R
