"""The sea plane of the ray tracer's scene, and the box test hull (``ship.hull: box``, the earlier stand-in for the
LCU 1610) in the body frame (x forward, y port, z up, waterline z = 0): :func:`landing_craft_hull`, whose home is
:mod:`shipsim.ship.model` with the other meshes (re-exported here: this module imports the model, never the other
way round).

Closed boxes, consistent with :func:`shipsim.ship.scatterers.landing_craft_scatterers`: the hull from keel
(z = -T) to the wing-wall tops (z = 2.8 m) over the waterline length, the raised bow ramp, the starboard-aft
pilothouse and the mast. Used by the ray-traced backend (as the sensing target's hull) and to sample
scatterer sets. Faces are counter-clockwise seen from outside (outward normals).
"""

from __future__ import annotations

import numpy as np

from .model import box, combine, landing_craft_hull  # noqa: F401 - the meshes have one home (shipsim.ship.model)


def sea_plane(half_size=3.0e5):
    """Two-triangle sea plane z = 0, normal +z, square of side 2 half_size [m] centred on the radar foot.

    Its diagonal runs along y = -x, so every radar-to-ship reflection point with x + y > 0 (the ship in front of
    the radar, within 45 deg of the +x line of sight and beyond) lies in one triangle: Sionna finds a specular
    point on one triangle only, and a diagonal between radar and ship would make sea paths depend on sampling.
    """
    L = float(half_size)
    v = np.array([[-L, -L, 0.0], [L, -L, 0.0], [L, L, 0.0], [-L, L, 0.0]])
    f = np.array([[0, 1, 3], [1, 2, 3]])
    return v, f
