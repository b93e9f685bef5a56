"""The box test hull (``ship.hull: box``, the earlier stand-in for the LCU 1610) in the body frame (x forward, y
port, z up, waterline z = 0), and the sea plane of the ray tracer's scene.

Closed boxes, consistent with :func:`shipsim.ship.scatterers.landing_craft_scatterers`: the hull from keel
(z = -T) to the wing-wall tops (z = 2.8 m) over the waterline length, the raised bow ramp, the starboard-aft
pilothouse and the mast. Used by the ray-traced backend (as the sensing target's hull) and to sample
scatterer sets. Faces are counter-clockwise seen from outside (outward normals).
"""

from __future__ import annotations

import numpy as np

from .model import box, combine  # noqa: F401 - the mesh primitives have one home (shipsim.ship.model)


def landing_craft_hull(length_overall=41.1, beam=8.8, draught=1.9):
    """(vertices [V, 3] [m], faces [F, 3]) of the landing-craft hull (a few closed boxes)."""
    hl = length_overall / 2 - 1.0
    hb = beam / 2
    parts = [
        box((-hl, -hb, -draught), (hl, hb, 2.8)),  # hull to the wing-wall tops
        box((hl, -3.2, 0.8), (hl + 1.1, 3.2, 3.6)),  # bow ramp, raised
        box((-18.2, -4.3, 2.8), (-11.8, -0.9, 6.5)),  # pilothouse, aft starboard
        box((-15.15, -2.75, 6.5), (-14.85, -2.45, 12.0)),  # mast
    ]
    return combine(parts)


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
