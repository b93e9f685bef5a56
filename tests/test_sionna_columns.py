"""The Sionna backend's plain-numpy parts, without Sionna: face planes and the columns of one traced pose
(shipsim.backends.sionna.decode.columns) from a hand-made set of Sionna path arrays."""

import numpy as np
import pytest

from shipsim.backends.sionna.decode import SCENE_KIND, SENSING, SPECULAR, columns
from shipsim.backends.sionna.scene import face_planes
from shipsim.constants import C0

RADAR = np.array([0.0, 0.0, 20.0])
SEA, WALL = 3, 7


def _planes():
    sea_v = np.array([[-1e3, -1e3, 0.0], [1e3, -1e3, 0.0], [1e3, 1e3, 0.0], [-1e3, 1e3, 0.0]])
    wall_v = np.array([[100.0, -50, -5], [100.0, 50, -5], [100.0, 50, 40], [100.0, -50, 40]])
    quad = np.array([[0, 1, 2], [0, 2, 3]])
    return {SEA: face_planes(sea_v, quad), WALL: face_planes(wall_v, quad[:, ::-1])}


def test_face_planes_groups_coplanar_faces_and_fixes_the_normal_sign():
    v = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [0, 0, 0]])
    f = np.array([[0, 1, 2], [0, 3, 2], [0, 1, 4], [0, 5, 1]])  # two coplanar faces of either winding, a wall, a
    nrm, d, group = face_planes(v, f)                             # degenerate face
    np.testing.assert_allclose(nrm[:3], [[0, 0, 1], [0, 0, 1], [0, 1, 0]], atol=1e-15)
    np.testing.assert_allclose(d[:3], 0.0, atol=1e-15)
    assert group[0] == group[1] != group[2] and group[3] == -1


def test_columns_of_one_pose():
    pts = np.array([[60.0, 0.0, 5.0], [70.0, 3.0, 8.0]])
    sqrt_rcs = np.array([2.0, 3.0])
    # candidates (depth-major [D=3, K]): 0 LOS of point 0; 1 sea bounce before point 1; 2 wall bounce after
    # point 0 (face 1); 3, 4 wall bounces after point 1 on the wall's two coplanar faces (one surface: the first
    # kept); 5 two sensing events (invalid); 6 a point index out of range; 7 flagged invalid by Sionna
    inter = np.array([[SENSING, SPECULAR, SENSING, SENSING, SENSING, SENSING, SENSING, SENSING],
                      [0, SENSING, SPECULAR, SPECULAR, SPECULAR, SENSING, 0, 0],
                      [0, 0, 0, 0, 0, 0, 0, 0]])
    prim = np.array([[0, 1, 0, 1, 1, 0, 5, 0], [0, 1, 1, 0, 1, 0, 0, 0], [0] * 8])
    obj = np.array([[-1, SEA, -1, -1, -1, -1, -1, -1], [-1, -1, WALL, WALL, WALL, -1, -1, -1], [-1] * 8])
    S = np.array([70.0 * 20 / 28, 3.0 * 20 / 28, 0.0])  # the sea point of point 1's sea leg
    vert = np.zeros((3, 8, 3))
    vert[0, 1] = S
    vert[1, 2] = [100.0, 0.0, 10.0]
    vert[1, 3] = vert[1, 4] = [100.0, 2.0, 12.0]
    sol = {"a": np.arange(1, 9) * (1 + 1j), "tau": np.arange(1, 9) * 1e-6, "inter": inter, "prim": prim,
           "obj": obj, "vert": vert, "valid": np.array([True] * 7 + [False])}
    wall_group = int(_planes()[WALL][2][1])
    out = columns(sol, pts, RADAR, sqrt_rcs, _planes(), SEA, sea_analytic=False)
    img_sea = np.array([0.0, 0.0, -20.0])
    img_wall = np.array([200.0, 0.0, 20.0])
    want = {(0, 0): (1, RADAR, RADAR), (1, 1): (2, img_sea, RADAR),
            (SCENE_KIND, 0, (-1, -1), (WALL, wall_group)): (3, RADAR, img_wall),
            (SCENE_KIND, 1, (-1, -1), (WALL, wall_group)): (4, RADAR, img_wall)}
    assert set(out) == set(want)
    for key, (k, vin, vout) in want.items():
        g, vi, vo, l32 = out[key]
        assert g == k * (1 + 1j) * sqrt_rcs[key[1]]
        np.testing.assert_allclose(vi, vin, atol=1e-9)
        np.testing.assert_allclose(vo, vout, atol=1e-9)
        assert l32 == pytest.approx(k * 1e-6 * C0)
    # with the analytic flat sea the sea bounces are left out (the image method gives them)
    assert set(columns(sol, pts, RADAR, sqrt_rcs, _planes(), SEA, sea_analytic=True)) == set(want) - {(1, 1)}
