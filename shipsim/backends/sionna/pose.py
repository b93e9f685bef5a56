"""Re-posing the loaded scene for one pulse: the hull's vertices, the target's orientation and centre, its points.

The hull's vertex positions are written from the float64 body-frame copy into the Mitsuba scene parameters; the
orientation and the pose centre are set as opaque Dr.Jit values from memory buffers (a Python literal would be
baked into the kernels, so every new pose would compile them again); the scattering points are placed at their
float64 poses, in the target's frame about the float32 centre Sionna uses.
"""

from __future__ import annotations

import numpy as np


def euler_from_matrix(R):
    """(roll, pitch, yaw) [rad] of R = Rz(yaw) Ry(pitch) Rx(roll), shape [..., 3, 3] -> 3 x [...]."""
    yaw = np.arctan2(R[..., 1, 0], R[..., 0, 0])
    pitch = -np.arcsin(np.clip(R[..., 2, 0], -1.0, 1.0))
    roll = np.arctan2(R[..., 2, 1], R[..., 2, 2])
    return roll, pitch, yaw


def set_pose(st, ref, R, points_world):
    """Pose the target of the loaded scene ``st`` (:class:`shipsim.backends.sionna.scene.SceneState`): reference
    point ``ref`` [3] [m], body-to-earth rotation ``R`` [3, 3], scattering points ``points_world`` [N, 3] [m]
    (earth frame)."""
    mi, dr = st.mi, st.dr
    v = ref[None, :] + st.hull_body @ R.T
    st.params[st.key] = dr.ravel(mi.Point3f(v.T.astype(np.float32)))
    st.params.update()
    roll, pitch, yaw = euler_from_matrix(R)
    # from a memory buffer, never from Python literals: a literal pose would be baked into the kernels
    o = mi.Point3f(np.array([[yaw], [pitch], [roll]], dtype=np.float32))
    dr.make_opaque(o)
    st.target._orientation = o
    c = ref + R @ st.box_centre  # centre of the posed body box (float64)
    pc = mi.Point3f(c.reshape(3, 1).astype(np.float32))
    dr.make_opaque(pc)
    st.target._shipsim_centre = pc
    c = np.asarray(pc.numpy(), np.float64).ravel()  # the float32 value Sionna will use
    lcs = (points_world - c[None, :]) @ R
    st.target.scattering_model.spst.lcs_positions = mi.Point3f(lcs.T.astype(np.float32))
