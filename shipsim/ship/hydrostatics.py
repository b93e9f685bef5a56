"""Hydrostatics and rigid-body mass of a wetted hull (numpy), and a parametric mono-hull of given form coefficients.

Displaced volume, centre of buoyancy and waterplane moments by the divergence theorem over the wetted panels (exact
for a polyhedral hull), the 6x6 hydrostatic stiffness about the reference point (the origin: midships, centre line,
waterline) and the 6x6 rigid-body mass matrix about it. Mass = rho V (free floating) unless a displacement is given;
the centre of gravity lies above the centre of buoyancy (x_G = x_B, y_G = y_B); its height from KG, or from GM,
GM_T = C44 / (m g). Radii of gyration about G, defaults (``DEFAULT_RADII``): k_xx = 0.40 B (the value
ShipParticulars uses for its roll period, within 0.30-0.40 B of Journee & Massie, Offshore Hydromechanics, TU Delft
2001, ch. 6 / ITTC 7.5-02-07-02.1), k_yy = k_zz = 0.25 L (same sources; ClosedFormRAO's yaw inertia uses 0.25 L
too). Body frame as :mod:`shipsim.ship.meshops`; used by :mod:`shipsim.motion.bem`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..constants import G, RHO_SEAWATER
from .meshops import _face_normals, _merge_vertices, clip_mesh

#: radii of gyration about G as fractions: k_xx / B, k_yy / L, k_zz / L (sources in the module docstring)
DEFAULT_RADII = (0.40, 0.25, 0.25)


@dataclass
class Hydrostatics:
    """Hydrostatics and mass properties about the reference point (origin, waterline) [SI].

    ``stiffness`` and ``mass_matrix`` are 6x6 in the order surge, sway, heave, roll, pitch, yaw (rotations about
    the body axes through the origin)."""

    volume: float
    centre_of_buoyancy: np.ndarray
    waterplane_area: float
    waterplane_centre: np.ndarray
    waterplane_moments: np.ndarray  # int x^2, int y^2, int xy over the waterplane [m^4]
    draught: float
    mass: float
    centre_of_gravity: np.ndarray
    radii_of_gyration: tuple
    gm_t: float
    gm_l: float
    kg: float
    bm_t: float
    bm_l: float
    stiffness: np.ndarray
    mass_matrix: np.ndarray
    rho: float
    g: float


def _tri_integrals(v, f):
    """Exact integrals over the wetted triangles of n_z times 1, x, y, z, z^2/2, xz, yz, x^2, y^2, xy."""
    p = v[f]  # [F, 3, 3]
    c = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    nz_da = 0.5 * c[:, 2]  # n_z dA (signed projected area)
    mids = 0.5 * (p[:, [0, 1, 2]] + p[:, [1, 2, 0]])  # edge midpoints: exact for degree 2
    x, y, z = mids[..., 0], mids[..., 1], mids[..., 2]
    terms = {"1": np.ones_like(x), "x": x, "y": y, "z": z, "zz2": 0.5 * z * z, "xz": x * z, "yz": y * z,
             "xx": x * x, "yy": y * y, "xy": x * y}
    return {k: float(np.sum(nz_da * t.mean(axis=1))) for k, t in terms.items()}


def hydrostatics(vertices, faces, *, rho=RHO_SEAWATER, g=G, mass=None, gm=None, kg=None, radii=None,
                 beam=None, length=None):
    """Hydrostatics and the rigid-body mass matrix of a wetted hull (numpy; see :class:`Hydrostatics`).

    vertices [V, 3], faces [F, 3] of the wetted surface (z <= 0, outward normals; a closed mesh is clipped first).
    ``mass`` [kg] (default rho V), ``gm`` [m] transverse GM or ``kg`` [m] height of G above the keel (one of them;
    neither: G at the waterline), ``radii`` = (k_xx, k_yy, k_zz) [m] about G (default DEFAULT_RADII times
    beam, length, length; beam/length default to the waterplane extents)."""
    v, f = np.asarray(vertices, float), np.asarray(faces, np.int64)
    if v[:, 2].max() > 1e-9 * max(np.ptp(v, axis=0).max(), 1.0):
        v, f = clip_mesh(v, f)
    it = _tri_integrals(v, f)
    vol = it["z"]
    if vol <= 0:
        raise ValueError(f"displaced volume {vol:g} m^3 <= 0: normals must point out of the hull")
    cob = np.array([it["xz"], it["yz"], it["zz2"]]) / vol
    awp = -it["1"]
    sx, sy = -it["x"], -it["y"]
    ixx, iyy, ixy = -it["xx"], -it["yy"], -it["xy"]  # int x^2, int y^2, int xy over the waterplane
    draught = float(-v[:, 2].min())
    m = rho * vol if mass is None else float(mass)
    if gm is not None and kg is not None:
        raise ValueError("give gm or kg, not both")
    if gm is not None:
        zg = (rho * (iyy + vol * cob[2]) - m * float(gm)) / m
    elif kg is not None:
        zg = float(kg) - draught
    else:
        zg = 0.0
    cog = np.array([cob[0], cob[1], zg])
    wl = v[np.abs(v[:, 2]) < 1e-9 * max(draught, 1.0)]
    if beam is None:
        beam = float(np.ptp(wl[:, 1])) if len(wl) else float(np.ptp(v[:, 1]))
    if length is None:
        length = float(np.ptp(wl[:, 0])) if len(wl) else float(np.ptp(v[:, 0]))
    if radii is None:
        radii = (DEFAULT_RADII[0] * beam, DEFAULT_RADII[1] * length, DEFAULT_RADII[2] * length)
    radii = tuple(float(r) for r in radii)
    rg = rho * g
    C = np.zeros((6, 6))
    C[2, 2] = rg * awp
    C[2, 3] = C[3, 2] = rg * sy
    C[2, 4] = C[4, 2] = -rg * sx
    C[3, 3] = rg * (iyy + vol * cob[2]) - m * g * zg
    C[3, 4] = C[4, 3] = -rg * ixy
    C[4, 4] = rg * (ixx + vol * cob[2]) - m * g * zg
    C[3, 5] = -rg * vol * cob[0] + m * g * cog[0]
    C[4, 5] = -rg * vol * cob[1] + m * g * cog[1]
    S = np.array([[0, -cog[2], cog[1]], [cog[2], 0, -cog[0]], [-cog[1], cog[0], 0]])
    I_g = m * np.diag(np.square(radii))
    I_o = I_g + m * (cog @ cog * np.eye(3) - np.outer(cog, cog))
    M = np.zeros((6, 6))
    M[:3, :3] = m * np.eye(3)
    M[:3, 3:] = -m * S
    M[3:, :3] = m * S
    M[3:, 3:] = I_o
    gm_t = C[3, 3] / (m * g)
    gm_l = C[4, 4] / (m * g)
    return Hydrostatics(volume=vol, centre_of_buoyancy=cob, waterplane_area=awp,
                        waterplane_centre=np.array([sx, sy]) / awp, waterplane_moments=np.array([ixx, iyy, ixy]),
                        draught=draught, mass=m, centre_of_gravity=cog, radii_of_gyration=radii, gm_t=gm_t,
                        gm_l=gm_l, kg=zg + draught, bm_t=iyy / vol, bm_l=ixx / vol, stiffness=C, mass_matrix=M,
                        rho=rho, g=g)



def parametric_hull(length, beam, draught, *, block_coefficient, waterplane_coefficient, midship_coefficient,
                    lcb=0.0, max_panel_size=None, nx=None, ng=None):
    """Wetted surface of a smooth mono-hull of given main particulars (a test and demonstration hull).

    Waterline half-breadth b(xi) = B/2 (1 - |xi|^p), xi = 2x/L, with p fore and aft chosen for Cw and the
    longitudinal centre of buoyancy ``lcb`` [m, + forward]; sections are superellipses |y/b|^m + |z/T|^m = 1 whose
    area coefficient falls from Cm amidships as Cm (1 - alpha xi^2), alpha chosen for Cb. Stations equally
    spaced, girth points equally spaced in arc length. Returns (vertices, faces) below z = 0 (open waterline)."""
    from scipy.optimize import fsolve
    from scipy.special import gamma

    L, B, T = float(length), float(beam), float(draught)
    cb, cw, cm = float(block_coefficient), float(waterplane_coefficient), float(midship_coefficient)
    xs = np.linspace(-1, 1, 4001)

    def shape(par):
        pf, pa, alpha = par
        b = np.where(xs >= 0, 1 - np.abs(xs) ** pf, 1 - np.abs(xs) ** pa)
        c = cm * (1 - alpha * xs * xs)
        return b, c

    def eqs(par):
        b, c = shape(par)
        a = b * c
        return [np.trapezoid(b, xs) / 2 - cw, np.trapezoid(a, xs) / 2 - cb,
                np.trapezoid(xs * a, xs) / np.trapezoid(a, xs) - lcb / (L / 2)]

    pf, pa, alpha = fsolve(eqs, [2.4, 2.4, 0.8])
    if not (0 < alpha < 1 and pf > 0.5 and pa > 0.5):
        raise ValueError(f"no hull of this family for Cb={cb}, Cw={cw}, Cm={cm}, lcb={lcb}")
    mgrid = np.geomspace(0.2, 60, 2000)
    cgrid = gamma(1 + 1 / mgrid) ** 2 / gamma(1 + 2 / mgrid)

    h = max_panel_size or min(L, B, T) / 6
    nx = nx or int(math.ceil(L / h))
    ng = ng or int(math.ceil((B / 2 + T) / h))
    xi = np.linspace(-1, 1, nx + 1)
    b = np.where(xi >= 0, 1 - np.abs(xi) ** pf, 1 - np.abs(xi) ** pa) * B / 2
    c = cm * (1 - alpha * xi * xi)
    th = np.linspace(0, np.pi / 2, 3001)
    verts = np.zeros((nx + 1, ng + 1, 3))
    for i in range(nx + 1):
        m = np.interp(c[i], cgrid, mgrid)
        yy = b[i] * np.cos(th) ** (2 / m)
        zz = -T * np.sin(th) ** (2 / m)
        s = np.concatenate([[0], np.cumsum(np.hypot(np.diff(yy), np.diff(zz)))])
        sg = np.linspace(0, s[-1], ng + 1)
        ys, zs = np.interp(sg, s, yy), np.interp(sg, s, zz)
        ys[-1] = 0.0
        zs[-1] = -T
        # port half: girth from the waterline (j = 0) down to the keel (j = ng)
        verts[i, :, 0] = xi[i] * L / 2
        verts[i, :, 1], verts[i, :, 2] = ys, zs
    nj = ng + 1
    vid = np.arange((nx + 1) * nj).reshape(nx + 1, nj)
    faces = []
    for i in range(nx):
        for j in range(ng):
            a, bq, cq, d = vid[i, j], vid[i + 1, j], vid[i + 1, j + 1], vid[i, j + 1]
            faces += [[a, d, cq], [a, cq, bq]]
    half = verts.reshape(-1, 3)
    faces = np.array(faces)
    v0, f0 = _merge_vertices(half, faces)
    nrm, _ = _face_normals(v0, f0)
    cen = v0[f0].mean(1)
    if np.mean(np.sum(nrm[:, 1:] * cen[:, 1:], 1)) < 0:  # outward normals (port half: +y, -z)
        faces = faces[:, [0, 2, 1]]
    mirrored = half * np.array([1.0, -1.0, 1.0])  # starboard half: the mirror image, exactly symmetric
    return _merge_vertices(np.concatenate([half, mirrored]), np.concatenate([faces, faces[:, [0, 2, 1]] + len(half)]))
