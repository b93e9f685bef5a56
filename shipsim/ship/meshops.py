"""Mesh operations for hydrodynamics: a triangle hull clipped at the waterline, refined to a panel size, tested for
port/starboard symmetry, and hashed (the mesh's identity in BEM provenance and cache keys).

All in shipsim's body frame (x forward, y port, z up, calm waterline z = 0; docs/conventions.md); vertices [V, 3]
[m], faces [F, 3] vertex indices, outward normals. numpy and scipy only. Used by :mod:`shipsim.motion.bem`
(module docstring there: the panel rule and the remeshing of planar groups).
"""

from __future__ import annotations

import hashlib
import math

import numpy as np

from ..constants import G

#: panels per shortest wavelength (max_panel_size = lambda_min / PANELS_PER_WAVELENGTH)
PANELS_PER_WAVELENGTH = 6.0
#: a triangle is remeshed when its longest edge exceeds this times max_panel_size (a right triangle of legs h
#: passes); the remeshed panels have a mean edge of about 0.95 h and edges of at most about 1.4 h
REFINE_TRIGGER = 1.5
#: the highest wave frequency of the default BEM grid [rad/s] (``shipsim.motion.bem.DEFAULT_OMEGA`` ends here):
#: the default of :func:`wetted_hull`'s panel rule
DEFAULT_OMEGA_MAX = 3.0


def panel_size_rule(omega_max, g=G, per_wavelength=PANELS_PER_WAVELENGTH):
    """Largest panel edge [m] for the shortest deep-water wavelength solved: 2 pi g / omega_max^2 / per_wavelength."""
    return 2 * math.pi * g / float(omega_max) ** 2 / per_wavelength


def _merge_vertices(v, f, tol=1e-7):
    """Merge vertices closer than ~tol (relative to the mesh size); drop degenerate faces."""
    v = np.asarray(v, float)
    f = np.asarray(f, np.int64)
    scale = max(np.ptp(v, axis=0).max(), 1e-12) if len(v) else 1.0
    key = np.round(v / (tol * scale)).astype(np.int64)
    _, idx, inv = np.unique(key, axis=0, return_index=True, return_inverse=True)
    inv = inv.reshape(-1)
    v2 = v[idx]
    f2 = inv[f]
    ok = (f2[:, 0] != f2[:, 1]) & (f2[:, 1] != f2[:, 2]) & (f2[:, 0] != f2[:, 2])
    f2 = f2[ok]
    area = 0.5 * np.linalg.norm(np.cross(v2[f2[:, 1]] - v2[f2[:, 0]], v2[f2[:, 2]] - v2[f2[:, 0]]), axis=1)
    f2 = f2[area > 1e-12 * scale * scale]
    used = np.unique(f2)
    remap = -np.ones(len(v2), np.int64)
    remap[used] = np.arange(used.size)
    return v2[used], remap[f2]


def clip_mesh(vertices, faces, normal=(0.0, 0.0, 1.0), offset=0.0):
    """Keep the part of a triangle mesh with ``normal . x <= offset`` (default: below the waterline z = 0).

    Triangles cut by the plane are clipped exactly (Sutherland-Hodgman) and fanned into triangles; faces lying in
    the plane are dropped (a waterplane lid is not hull). Returns (vertices [V, 3], faces [F, 3])."""
    v = np.asarray(vertices, float)
    f = np.asarray(faces, np.int64)
    n = np.asarray(normal, float)
    n = n / np.linalg.norm(n)
    s = v @ n - offset
    scale = max(np.ptp(v, axis=0).max(), 1e-12)
    eps = 1e-9 * scale
    sf = s[f]
    below = np.all(sf <= eps, axis=1)
    on_plane = np.all(np.abs(sf) <= eps, axis=1)
    above = np.all(sf >= -eps, axis=1) & ~below
    out_v = [v]
    out_f = [f[below & ~on_plane]]
    nv = len(v)
    for tri in f[~below & ~above]:
        poly = []
        for a, b in ((tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0])):
            pa, pb, sa, sb = v[a], v[b], s[a], s[b]
            if sa <= eps:
                poly.append(pa)
            if (sa < -eps and sb > eps) or (sa > eps and sb < -eps):
                t = sa / (sa - sb)
                poly.append(pa + t * (pb - pa))
        if len(poly) < 3:
            continue
        poly = np.array(poly)
        poly -= np.outer(poly @ n - offset, n) * (np.abs(poly @ n - offset) <= 10 * eps)[:, None]  # snap to plane
        idx = np.arange(nv, nv + len(poly))
        nv += len(poly)
        out_v.append(poly)
        out_f.append(np.array([[idx[0], idx[k], idx[k + 1]] for k in range(1, len(poly) - 1)]))
    return _merge_vertices(np.concatenate(out_v), np.concatenate([x.reshape(-1, 3) for x in out_f]))


def _face_normals(v, f):
    c = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    return c / np.linalg.norm(c, axis=1, keepdims=True), 0.5 * np.linalg.norm(c, axis=1)


def _remesh_planar_group(v, tris, n, h):
    """Delaunay remesh of a convex planar group of triangles (vertex-index triples) at spacing h.
    Returns (points [P, 3], faces [Q, 3]) with faces oriented along n."""
    from scipy.spatial import Delaunay

    edges = {}
    for t in tris:
        for a, b in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0])):
            key = (min(a, b), max(a, b))
            edges[key] = edges.get(key, 0) + 1
    boundary = [e for e, c in edges.items() if c == 1]
    p0 = v[tris[0][0]]
    e1 = v[boundary[0][1]] - v[boundary[0][0]]
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    to2 = lambda p: np.stack([(p - p0) @ e1, (p - p0) @ e2], axis=-1)  # noqa: E731
    pts = [v[np.unique(np.array(tris))]]
    seg = []
    for a, b in boundary:
        m = int(math.ceil(np.linalg.norm(v[b] - v[a]) / h - 1e-9))
        t = np.arange(1, m)[:, None] / m
        pts.append(v[a] + t * (v[b] - v[a]))
        seg.append((v[a], v[b]))
    bpts = np.concatenate(pts)
    b2 = to2(bpts)
    lo, hi = b2.min(0), b2.max(0)
    dy = h * math.sqrt(3) / 2
    span = hi - lo
    nr = max(0, int(round(span[1] / dy)) - 1)  # interior rows, evenly spaced across the group
    nc = max(1, int(round(span[0] / h)))
    rows = []
    for j in range(nr):
        yy = lo[1] + span[1] * (j + 1) / (nr + 1)
        xx = lo[0] + span[0] * (np.arange(nc + 1) + (0.5 if j % 2 else 0.0)) / nc
        rows.append(np.stack([xx, np.full_like(xx, yy)], axis=1))
    inner = np.concatenate(rows) if rows else np.zeros((0, 2))
    if inner.size:
        # inside every triangle-free convex region: test against the group triangles, and keep a margin from edges
        tri2 = np.array([to2(v[list(t)]) for t in tris])
        inside = np.zeros(len(inner), bool)
        for a, b, c in tri2:
            d = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
            l1 = ((b[0] - inner[:, 0]) * (c[1] - inner[:, 1]) - (b[1] - inner[:, 1]) * (c[0] - inner[:, 0])) / d
            l2 = ((c[0] - inner[:, 0]) * (a[1] - inner[:, 1]) - (c[1] - inner[:, 1]) * (a[0] - inner[:, 0])) / d
            inside |= (l1 >= 0) & (l2 >= 0) & (1 - l1 - l2 >= 0)
        inner = inner[inside]
        for pa, pb in seg:
            a2, b2_ = to2(pa), to2(pb)
            d = b2_ - a2
            t = np.clip(((inner - a2) @ d) / (d @ d), 0, 1)
            dist = np.linalg.norm(inner - (a2 + t[:, None] * d), axis=1)
            inner = inner[dist > 0.3 * h]
    all2 = np.concatenate([b2, inner])
    all3 = p0 + all2[:, :1] * e1 + all2[:, 1:] * e2
    tri = Delaunay(all2).simplices
    a, b, c = (all2[tri[:, i]] for i in range(3))
    area2 = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    keep = np.abs(area2) > 1e-10 * h * h
    tri, area2 = tri[keep], area2[keep]
    tri = np.where((area2 > 0)[:, None], tri, tri[:, [0, 2, 1]])  # counter-clockwise in (e1, e2): normal = n
    return all3, tri


def refine_mesh(vertices, faces, max_panel_size):
    """Refine a triangle mesh so that panels have edges of about ``max_panel_size`` [m].

    Triangles whose longest edge is at most REFINE_TRIGGER (1.5) x max_panel_size are kept. Larger ones are
    grouped into connected coplanar sets; a convex set
    is remeshed as a whole (Delaunay of its boundary sampled at the panel size plus an equilateral lattice), any
    other triangle on its own. Shared edges are sampled identically, so the result is conforming."""
    v, f = _merge_vertices(vertices, faces)
    h = float(max_panel_size)
    if h <= 0:
        raise ValueError(f"max_panel_size: must be > 0, got {max_panel_size!r}")
    tri = v[f]
    elen = np.linalg.norm(tri[:, [1, 2, 0]] - tri, axis=2).max(axis=1)
    big = np.nonzero(elen > REFINE_TRIGGER * h)[0]
    if big.size == 0:
        return v, f
    nrm, area = _face_normals(v, f)
    scale = max(np.ptp(v, axis=0).max(), 1e-12)
    plane = np.concatenate([np.round(nrm * 1e6), np.round((np.sum(nrm * tri[:, 0], 1) / scale * 1e6))[:, None]], 1)
    # union-find over big faces sharing an edge and a plane
    parent = {i: i for i in big}

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    edge_owner = {}
    for i in big:
        for a, b in ((f[i, 0], f[i, 1]), (f[i, 1], f[i, 2]), (f[i, 2], f[i, 0])):
            key = (min(a, b), max(a, b))
            j = edge_owner.get(key)
            if j is not None and np.array_equal(plane[i], plane[j]):
                parent[find(i)] = find(j)
            edge_owner.setdefault(key, i)
    groups = {}
    for i in big:
        groups.setdefault(find(i), []).append(i)
    out_v, out_f, nv = [v], [np.delete(f, big, axis=0)], len(v)
    from scipy.spatial import ConvexHull

    for members in groups.values():
        n = nrm[members[0]]
        sets = [members]
        if len(members) > 1:
            idx = np.unique(f[members])
            p = v[idx]
            e1 = p[1] - p[0]
            e1 /= np.linalg.norm(e1)
            e2 = np.cross(n, e1)
            try:
                hull_area = ConvexHull(np.stack([(p - p[0]) @ e1, (p - p[0]) @ e2], 1)).volume
            except Exception:  # noqa: BLE001 - degenerate set: treat triangle by triangle
                hull_area = np.inf
            if abs(hull_area - area[members].sum()) > 1e-6 * area[members].sum():
                sets = [[m] for m in members]
        for s in sets:
            pts, tris = _remesh_planar_group(v, [tuple(f[m]) for m in s], n, h)
            out_v.append(pts)
            out_f.append(tris + nv)
            nv += len(pts)
    return _merge_vertices(np.concatenate(out_v), np.concatenate(out_f))


def _points_on_mesh(points, v, f, tol):
    """True for each point lying on some triangle of (v, f) within tol [m]."""
    p0, p1, p2 = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    e1, e2 = p1 - p0, p2 - p0
    nrm = np.cross(e1, e2)
    nn = np.linalg.norm(nrm, axis=1)
    nrm = nrm / nn[:, None]
    d11, d12, d22 = np.sum(e1 * e1, 1), np.sum(e1 * e2, 1), np.sum(e2 * e2, 1)
    det = d11 * d22 - d12 * d12
    out = np.zeros(len(points), bool)
    for k, q in enumerate(points):
        r = q - p0
        dist = np.abs(np.sum(r * nrm, 1))
        r1, r2 = np.sum(r * e1, 1), np.sum(r * e2, 1)
        a = (d22 * r1 - d12 * r2) / det
        b = (d11 * r2 - d12 * r1) / det
        lt = tol / np.sqrt(np.maximum(d11, d22))
        out[k] = np.any((dist <= tol) & (a >= -lt) & (b >= -lt) & (a + b <= 1 + lt))
    return out


def is_port_starboard_symmetric(vertices, faces, tol=1e-6):
    """True when the surface is its own mirror image in y = 0: every mirrored vertex, edge midpoint and face
    centroid lies on the mesh (within tol x its size)."""
    v, f = np.asarray(vertices, float), np.asarray(faces, np.int64)
    scale = max(np.ptp(v, axis=0).max(), 1e-12)
    tri = v[f]
    pts = np.concatenate([v, tri.mean(1), 0.5 * (tri + tri[:, [1, 2, 0]]).reshape(-1, 3)])
    return bool(np.all(_points_on_mesh(pts * np.array([1.0, -1.0, 1.0]), v, f, tol * scale)))


def wetted_hull(vertices, faces, max_panel_size=None, *, omega_max=DEFAULT_OMEGA_MAX, g=G):
    """The wetted hull of a triangle mesh in the body frame: clipped at z = 0, refined to ``max_panel_size`` [m]
    (default :func:`panel_size_rule` of ``omega_max``). Returns (vertices [V, 3] [m], faces [F, 3])."""
    h = panel_size_rule(omega_max, g) if max_panel_size is None else float(max_panel_size)
    v, f = clip_mesh(vertices, faces)
    if len(f) == 0:
        raise ValueError("the mesh has no panel below the waterline z = 0 (body frame: z up, waterline at 0)")
    if is_port_starboard_symmetric(v, f):  # refine the port half and mirror it: the result is exactly symmetric
        hv, hf = refine_mesh(*clip_mesh(v, f, normal=(0.0, -1.0, 0.0), offset=0.0), h)
        mv = hv * np.array([1.0, -1.0, 1.0])
        return _merge_vertices(np.concatenate([hv, mv]), np.concatenate([hf, hf[:, [0, 2, 1]] + len(hv)]))
    return refine_mesh(v, f, h)


def mesh_sha256(vertices, faces):
    """sha256 of the float64 vertices and int64 faces (the mesh's identity in provenance and cache keys)."""
    hsh = hashlib.sha256()
    hsh.update(np.ascontiguousarray(vertices, dtype="<f8").tobytes())
    hsh.update(np.ascontiguousarray(faces, dtype="<i8").tobytes())
    return hsh.hexdigest()
