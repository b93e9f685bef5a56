"""Point scatterers derived from a hull mesh: its plates, their edges and corners, with physical-optics RCS values.

The mesh's faces above the calm waterline are grouped into **plates**: connected faces whose outward normals fall
in one direction bin (10 deg of azimuth by 10 deg of elevation; coplanar faces of different parts that touch, such
as a hull side and the bulwark above it, are one plate). Plates facing within 70 deg of straight up or down are
left out (at low grazing their return is negligible: the deck, the bottom).

**RCS of a plate, aspect-averaged.** A flat PEC plate seen monostatically at grazing incidence, its normal tilted
by alpha from the horizontal, returns sigma(phi) = (4 pi / lambda^2) |int h(x) exp(2 j k phi x) dx|^2 near its
normal (x the horizontal coordinate across the plate, h(x) the plate's slant height there), times
cos^2(alpha) sinc^2(k h sin alpha) for the tilt. By Parseval its mean over the 2 pi of azimuth is

    sigma_bar = (1 / lambda) int h(x)^2 cos^2(alpha) sinc^2(k h(x) sin alpha) dx        [m^2]

(W H^2 / lambda for a vertical W x H rectangle; the same for a horizontally curved strip of the same height and
girth). h(x) counts only the part of the plate lit from its own normal direction at grazing: samples of the plate
(every ``SAMPLE_M``) whose ray towards the radar hits another face are shadowed (numpy ray-triangle tests against
the whole mesh), so the inner face of a bulwark behind the other bulwark, and the parts of a deckhouse hidden by
a wing wall, count as PO's ray-cast shadowing counts them.

**Points.** Each plate's sigma_bar is shared by points on its boundary above the water: its corners and points
every ``spacing`` along its edges (the waterline cut is not an edge), labelled by the part and the feature: a
``corner``, a convex ``edge`` (wedge) or a concave ``dihedral`` (the deck-bulwark and deck-deckhouse junctions);
the highest point of the ship is the ``mast_top``. Every point of a plate carries the horizontal direction of the
plate's normal (raised to the radar's grazing angle) and the lobe exponent p = 2 pi (2 min(W, H) / lambda)^2, capped at ``MAX_LOBE`` (the lobe as wide
as the plate's narrower PO lobe, lambda / (2 min(W, H))), so its sigma = rcs cos^p(theta)
(:class:`~shipsim.ship.scatterers.ScattererSet`) averages over azimuth to the plate's sigma_bar: rcs =
sigma_bar / M(p) / n, M(p) = Gamma((p + 1)/2) / (2 sqrt(pi) Gamma(p/2 + 1)) the azimuth mean of cos^p over the
plate's front half. The point model's aspect-averaged RCS is then the sum of the plates' sigma_bar: tested against
the ``po`` backend's RCS against aspect (tests/test_ship_points.py, docs/ship-model.md for the tolerance).
"""

from __future__ import annotations

import math

import numpy as np

from .meshops import _merge_vertices, clip_mesh, mesh_sha256

#: sample spacing over a plate for its height profile and its shadowing [m]
SAMPLE_M = 0.2
#: plates facing within this of the vertical are left out [deg]
MAX_TILT_DEG = 70.0
#: direction bins of the plate grouping [deg]
BIN_DEG = 10.0
#: largest lobe exponent (a lobe of about +-0.4 deg at half power)
MAX_LOBE = 1.0e5
#: scale of the isotropic edge-diffraction floor of a plate (1: H^2 / pi, the physical-optics value at 45 deg
#: off its normal)
EDGE_FLOOR = 0.04
#: default spacing of the points along the edges [m]
DEFAULT_SPACING = 4.0


def lobe_mean(p):
    """M(p): the mean of max(0, cos phi)^p over phi in [0, 2 pi)."""
    p = np.asarray(p, float)
    lg = np.vectorize(math.lgamma, otypes=[float])  # log Gamma (math's: scipy.special costs 0.2 s to import)
    return np.exp(lg((p + 1) / 2) - lg(p / 2 + 1)) / (2 * math.sqrt(math.pi))


def _plates(v, f):
    """Group faces into plates: list of face-index arrays (module docstring)."""
    a = v[f]
    cr = np.cross(a[:, 1] - a[:, 0], a[:, 2] - a[:, 0])
    area = 0.5 * np.linalg.norm(cr, axis=1)
    n = cr / np.maximum(2 * area, 1e-300)[:, None]
    el = np.degrees(np.arcsin(np.clip(n[:, 2], -1, 1)))
    az = np.degrees(np.arctan2(n[:, 1], n[:, 0]))
    key = np.stack([np.floor((az + BIN_DEG / 2) / BIN_DEG) % round(360 / BIN_DEG),
                    np.floor((el + BIN_DEG / 2) / BIN_DEG)], 1).astype(np.int64)
    keep = (np.abs(el) < MAX_TILT_DEG) & (area > 1e-9)
    # union-find over faces sharing a vertex inside one bin
    parent = np.arange(len(f))

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    by_vertex = {}
    for i in np.nonzero(keep)[0]:
        for vi in f[i]:
            by_vertex.setdefault((int(vi), int(key[i, 0]), int(key[i, 1])), []).append(int(i))
    for faces in by_vertex.values():
        r0 = find(faces[0])
        for j in faces[1:]:
            rj = find(j)
            if rj != r0:
                parent[rj] = r0
    groups = {}
    for i in np.nonzero(keep)[0]:
        groups.setdefault(find(int(i)), []).append(int(i))
    return [np.array(g) for g in groups.values()], n, area


def _samples(v, f, faces, step):
    """Points every ~step over the faces, with the area each stands for: (points [N, 3], weights [N])."""
    pts, wts = [], []
    for i in faces:
        p0, p1, p2 = v[f[i]]
        e = max(np.linalg.norm(p1 - p0), np.linalg.norm(p2 - p1), np.linalg.norm(p0 - p2))
        m = max(1, int(math.ceil(e / step)))
        ii, jj = np.meshgrid(np.arange(m), np.arange(m), indexing="ij")
        up = (ii + jj) < m
        a = (ii[up] + 1 / 3) / m
        b = (jj[up] + 1 / 3) / m
        dn = (ii + jj) < m - 1
        a2 = (ii[dn] + 2 / 3) / m
        b2 = (jj[dn] + 2 / 3) / m
        A = np.concatenate([a, a2])
        Bc = np.concatenate([b, b2])
        q = p0[None, :] + A[:, None] * (p1 - p0)[None, :] + Bc[:, None] * (p2 - p0)[None, :]
        area = 0.5 * np.linalg.norm(np.cross(p1 - p0, p2 - p0))
        pts.append(q)
        wts.append(np.full(len(q), area / (m * m)))
    return np.concatenate(pts), np.concatenate(wts)


#: most ray-triangle tests of the hull-point visibility (samples x faces): the LCU 1610 needs 1.1e8 (seconds);
#: 2e9 is about a minute of numpy on 2 cores. A finer mesh is refused before the test starts, naming the work
MAX_RAY_TESTS = 2e9
#: the working arrays of one chunk of rays against every face [bytes] (about 5 arrays of chunk x faces x 3 doubles)
CHUNK_BYTES = 128 * 2**20


def sample_count(v, f, step=SAMPLE_M):
    """How many points :func:`_samples` puts on the faces ``f`` of ``v`` [m] (m^2 per face, m = ceil(longest
    edge / step)): counted without making them."""
    p = v[f]
    e = np.max(np.linalg.norm(p[:, [1, 2, 0]] - p, axis=2), axis=1)
    m = np.maximum(1, np.ceil(e / step))
    return int(np.sum(m * m))


def check_visibility_work(v, f, step=SAMPLE_M):
    """ValueError (one line) when the visibility test of the hull's samples against its faces would exceed
    :data:`MAX_RAY_TESTS`; else the number of tests."""
    n = sample_count(v, f, step) * len(f)
    if n > MAX_RAY_TESTS:
        raise ValueError(f"the hull-point visibility test of this mesh ({len(f)} faces above the waterline, "
                         f"{sample_count(v, f, step)} samples) would be {n:.3g} ray-triangle tests, above the limit "
                         f"{MAX_RAY_TESTS:.0e}: use a coarser mesh (fewer, larger faces), or give the points as "
                         "ship.scatterers: FILE")
    return n


def _blocked(origins, d, v, f, eps=1e-3, chunk=4096):
    """True where the ray origins + t d (t > eps) meets a triangle of (v, f) (Moller-Trumbore, numpy). Rays go in
    chunks of at most ``chunk`` and of at most :data:`CHUNK_BYTES` of working arrays (each ray's answer is its
    own: the chunking changes no result)."""
    chunk = max(1, min(int(chunk), int(CHUNK_BYTES // (5 * 24 * max(1, len(f))))))
    p0, e1, e2 = v[f[:, 0]], v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]
    pv = np.cross(d, e2)  # [F, 3]
    det = np.einsum("fi,fi->f", e1, pv)
    ok = np.abs(det) > 1e-12
    p0, e1, e2, pv, det = p0[ok], e1[ok], e2[ok], pv[ok], det[ok]
    inv = 1.0 / det
    out = np.zeros(len(origins), bool)
    for s in range(0, len(origins), chunk):
        o = origins[s:s + chunk]
        tv = o[:, None, :] - p0[None, :, :]
        u = np.einsum("nfi,fi->nf", tv, pv) * inv
        qv = np.cross(tv, e1[None, :, :])
        w = np.einsum("i,nfi->nf", d, qv) * inv
        t = np.einsum("fi,nfi->nf", e2, qv) * inv
        hit = (u >= 0) & (w >= 0) & (u + w <= 1) & (t > eps)
        out[s:s + chunk] = hit.any(axis=1)
    return out


_GEOMETRY = {}


def _plate_geometry(vertices, faces, sample=SAMPLE_M):
    """The wavelength-free part of :func:`plate_features`: the clipped, merged mesh and, per plate, its faces,
    normals and the slant-height profile h(x) of its lit part [m]. Costly (a ray test of every sample against the
    whole mesh: seconds for the LCU), so it is kept per mesh in the process and on disk (:mod:`shipsim.cache`,
    namespace ``hull_plates``: keyed by the mesh's bytes, ``sample`` and the code of this module and of
    :mod:`shipsim.ship.meshops`; verified on read)."""
    from .. import cache

    key = cache.key_of({"mesh": mesh_sha256(vertices, faces), "sample": repr(sample), "code": _code()})
    if key in _GEOMETRY:
        return _GEOMETRY[key]
    hit = cache.load("hull_plates", key)
    if hit is not None:
        _GEOMETRY[key] = _unpack(hit)
        return _GEOMETRY[key]
    v, f = clip_mesh(vertices, faces, normal=(0.0, 0.0, -1.0), offset=0.0)  # keep z >= 0
    v, f = _merge_vertices(v, f, tol=1e-6)
    check_visibility_work(v, f, sample)  # a CAD-fine mesh is refused here, not after an hour or out of memory
    groups, n, area = _plates(v, f)
    out = []
    for g in groups:
        nm = (n[g] * area[g, None]).sum(0)
        nm /= np.linalg.norm(nm)
        nh = np.array([nm[0], nm[1], 0.0])
        nh /= np.linalg.norm(nh)
        ew = np.array([-nh[1], nh[0], 0.0])  # horizontal, in the plate
        pts, wts = _samples(v, f, g, sample)
        lit = ~_blocked(pts + 1e-4 * nm, nh, v, f)
        if not lit.any():
            continue
        x = pts[lit] @ ew
        bins = np.floor((x - x.min()) / sample).astype(np.int64)
        h = np.bincount(bins, weights=wts[lit]) / sample  # slant height of the lit part per strip
        out.append({"faces": g, "normal": nm, "horizontal_normal": nh, "h": h, "lit_area": float(np.sum(wts[lit]))})
    _GEOMETRY[key] = (out, (v, f), n)
    cache.store("hull_plates", key, _pack(_GEOMETRY[key]))
    return _GEOMETRY[key]


def _code(*modules):
    """SHA-256 of the code of this module, meshops and ``modules`` (file names beside them), read once per
    process by :func:`shipsim.cache.code_digest` (the plates' and the points' cache keys)."""
    from pathlib import Path

    from .. import cache

    here = Path(__file__).parent
    return cache.code_digest(*(here / n for n in ("points.py", "meshops.py", *modules)))


def _pack(geometry):
    """The plates, clipped mesh and face normals as flat arrays (for :mod:`shipsim.cache`)."""
    plates, (v, f), n = geometry
    faces = [np.asarray(p["faces"], np.int64) for p in plates]
    hs = [np.asarray(p["h"], float) for p in plates]
    return {"vertices": v, "faces": f, "face_normals": n,
            "plate_faces": np.concatenate(faces) if faces else np.zeros(0, np.int64),
            "plate_face_counts": np.array([len(a) for a in faces], np.int64),
            "plate_h": np.concatenate(hs) if hs else np.zeros(0),
            "plate_h_counts": np.array([len(a) for a in hs], np.int64),
            "plate_normal": np.array([p["normal"] for p in plates]).reshape(-1, 3),
            "plate_horizontal_normal": np.array([p["horizontal_normal"] for p in plates]).reshape(-1, 3),
            "plate_lit_area": np.array([p["lit_area"] for p in plates], float)}


def _unpack(a):
    """:func:`_pack`'s inverse."""
    fo = np.concatenate([[0], np.cumsum(a["plate_face_counts"])])
    ho = np.concatenate([[0], np.cumsum(a["plate_h_counts"])])
    plates = [{"faces": np.array(a["plate_faces"][fo[i]:fo[i + 1]]), "normal": np.array(a["plate_normal"][i]),
               "horizontal_normal": np.array(a["plate_horizontal_normal"][i]),
               "h": np.array(a["plate_h"][ho[i]:ho[i + 1]]), "lit_area": float(a["plate_lit_area"][i])}
              for i in range(len(a["plate_lit_area"]))]
    return plates, (np.array(a["vertices"]), np.array(a["faces"])), np.array(a["face_normals"])


def plate_features(vertices, faces, wavelength, grazing_rad=0.0, sample=SAMPLE_M):
    """The plates of a mesh above the calm waterline (body frame) with their aspect-averaged RCS (module
    docstring): list of dicts with ``faces`` (indices into the clipped mesh), ``normal`` (mean outward unit
    normal), ``sigma`` [m^2] (sigma_bar at ``wavelength`` [m] for a radar at ``grazing_rad``), ``width`` W and
    ``height`` H [m] of its lit part, ``lobe`` p; and the clipped, merged (vertices, faces)."""
    geo, (v, f), _ = _plate_geometry(vertices, faces, sample)
    k = 2 * math.pi / wavelength
    out = []
    for pl in geo:
        nm, h = pl["normal"], pl["h"]
        alpha = math.asin(max(-1.0, min(1.0, nm[2])))
        tilt = math.sin(alpha - grazing_rad)
        sinc = np.sinc(k * h * tilt / math.pi)  # numpy's sinc is sin(pi x)/(pi x)
        sigma = float(np.sum(h * h * (math.cos(alpha - grazing_rad) ** 2) * sinc * sinc) * sample / wavelength)
        if sigma <= 0:
            continue
        width = float(np.count_nonzero(h) * sample)
        height = pl["lit_area"] / max(width, 1e-9)
        p = min(MAX_LOBE, 2 * math.pi * (2 * min(width, height) / wavelength) ** 2)
        out.append({**pl, "sigma": sigma, "width": width, "height": height, "lobe": max(1.0, p)})
    return out, (v, f)


def _edge_kind(v, f, n, fa, fb):
    """'edge' (convex), 'dihedral' (concave) or None (flat) between faces fa and fb."""
    if abs(float(n[fa] @ n[fb])) > math.cos(math.radians(5.0)):
        return None
    cb = v[f[fb]].mean(0) - v[f[fa]].mean(0)
    return "edge" if float(cb @ n[fa]) < 0 else "dihedral"


def _junction(v, f, n, q, nplate, toward):
    """True where the points ``q`` [E, 3] lie on a face (within 2 mm, inside it) whose normal is across the plate
    normals ``nplate`` [E, 3] (|cos| < 0.3) and faces ``toward`` [E, 3] (the plate's side): a concave junction."""
    a = v[f]
    out = np.zeros(len(q), bool)
    for k in range(len(q)):
        d = np.einsum("fi,fi->f", n, q[k][None, :] - a[:, 0])
        cand = np.nonzero((np.abs(d) < 2e-3) & (np.abs(n @ nplate[k]) < 0.3) & (n @ toward[k] > 0.1))[0]
        for c in cand:
            p0, p1, p2 = a[c]
            w = q[k] - p0
            e1, e2 = p1 - p0, p2 - p0
            d00, d01, d11 = e1 @ e1, e1 @ e2, e2 @ e2
            d20, d21 = w @ e1, w @ e2
            den = d00 * d11 - d01 * d01
            if den <= 0:
                continue
            bb = (d11 * d20 - d01 * d21) / den
            cc = (d00 * d21 - d01 * d20) / den
            if bb >= -1e-6 and cc >= -1e-6 and bb + cc <= 1 + 1e-6:
                out[k] = True
                break
    return out


def hull_points(model_or_mesh, wavelength, spacing=DEFAULT_SPACING, grazing_rad=0.0):
    """The point scatterers of a hull (:class:`shipsim.ship.model.HullModel` or (vertices, faces), body frame) at
    ``wavelength`` [m] for a radar at grazing ``grazing_rad``: :class:`~shipsim.ship.scatterers.ScattererSet`
    with normals and lobe exponents (module docstring). ``spacing`` [m]: the largest distance between the points
    along an edge.

    The finished set is kept on disk like the plates (:mod:`shipsim.cache`, namespace ``hull_points``: keyed by
    the mesh's bytes, its parts, ``wavelength``, ``spacing``, ``grazing_rad`` and the code of this module, of
    :mod:`shipsim.ship.meshops` and :mod:`shipsim.ship.scatterers`; verified on read): a run of the default ship
    then neither builds it nor imports what builds it."""
    import hashlib
    import json

    import scipy

    from .. import cache

    if hasattr(model_or_mesh, "mesh"):
        vert, fac = model_or_mesh.mesh()
        part_of = np.concatenate([np.full(len(p.faces), i) for i, p in enumerate(model_or_mesh.parts)])
        names = [p.name for p in model_or_mesh.parts]
        source = f"points of the {model_or_mesh.name} hull"
    else:
        vert, fac = model_or_mesh
        part_of = np.zeros(len(fac), int)
        names = ["hull"]
        source = "points of the hull mesh"
    vert = np.asarray(vert, dtype=float)  # computed in float64 whatever the mesh's type (the key is of these bytes)
    fac = np.asarray(fac)
    parts = hashlib.sha256(np.ascontiguousarray(part_of, "<i8").tobytes()).hexdigest()
    key = cache.key_of({"mesh": mesh_sha256(vert, fac), "parts": parts, "names": names, "source": source,
                        "wavelength": repr(float(wavelength)), "spacing": repr(float(spacing)),
                        "grazing": repr(float(grazing_rad)), "scipy": scipy.__version__,
                        "code": _code("scatterers.py")})
    hit = _cached_points(cache.load("hull_points", key), source)
    if hit is not None:
        return hit
    out = _hull_points(vert, fac, part_of, names, source, wavelength, spacing, grazing_rad)
    text = np.frombuffer(json.dumps(out.labels).encode(), np.uint8).astype(np.int64)
    cache.store("hull_points", key, {"positions": out.positions, "rcs": out.rcs, "normals": out.normals,
                                     "lobe_exponent": out.lobe_exponent, "labels": text})
    return out


def _cached_points(hit, source):
    """The ScattererSet of a cache file's arrays, or None when they are not a whole, consistent point set (any
    damage that passed the file's checksum: a miss, rebuilt)."""
    import json

    from .scatterers import ScattererSet

    if hit is None:
        return None
    try:
        pos, rcs, nrm, lobe = (np.array(hit[k], dtype=float) for k in ("positions", "rcs", "normals",
                                                                        "lobe_exponent"))
        labels = json.loads(np.asarray(hit["labels"]).astype(np.uint8).tobytes().decode())
        n = rcs.shape[0]
        if not (pos.shape == (n, 3) and nrm.shape == (n, 3) and lobe.shape == (n,) and isinstance(labels, list)
                and len(labels) == n and all(isinstance(x, str) for x in labels)):
            return None
        return ScattererSet(pos, rcs, labels, source=source, normals=nrm, lobe_exponent=lobe)
    except Exception:  # noqa: BLE001 - a damaged entry is a miss
        return None


def _hull_points(vert, fac, part_of, names, source, wavelength, spacing, grazing_rad):
    """:func:`hull_points`, computed."""
    from scipy.spatial import cKDTree

    from .scatterers import ScattererSet

    plates, (v, f) = plate_features(vert, fac, wavelength, grazing_rad)
    n = _plate_geometry(vert, fac)[2]
    # the part of each clipped face: the original face of the nearest centroid and normal
    n0 = np.cross(vert[fac[:, 1]] - vert[fac[:, 0]], vert[fac[:, 2]] - vert[fac[:, 0]])
    n0 /= np.maximum(np.linalg.norm(n0, axis=1), 1e-300)[:, None]
    tree = cKDTree(np.concatenate([vert[fac].mean(1), 50.0 * n0], 1))
    face_part = part_of[tree.query(np.concatenate([v[f].mean(1), 50.0 * n], 1))[1]]
    edges = {}
    for i, tri in enumerate(f):
        for a_, b_ in ((tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0])):
            edges.setdefault((min(a_, b_), max(a_, b_)), []).append(i)
    pos, rcs, lab, nrm, lobe = [], [], [], [], []
    zmax = float(vert[:, 2].max())
    for pl in plates:
        g = set(pl["faces"].tolist())
        bnd = []
        for i in pl["faces"]:
            tri = f[i]
            for a_, b_ in ((tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0])):
                e = (min(a_, b_), max(a_, b_))
                if sum(j in g for j in edges[e]) > 1:
                    continue  # inside the plate
                if abs(v[a_, 2]) < 1e-6 and abs(v[b_, 2]) < 1e-6:
                    continue  # the waterline cut
                bnd.append((a_, b_, i))
        if not bnd:
            continue
        part = names[int(np.bincount(face_part[pl["faces"]]).argmax())]
        mids = np.array([(v[a_] + v[b_]) / 2 for a_, b_, _ in bnd])
        cen = v[f[pl["faces"]]].mean((0, 1))
        inward = cen[None, :] - mids
        inward /= np.maximum(np.linalg.norm(inward, axis=1), 1e-12)[:, None]
        nm = np.tile(pl["normal"], (len(bnd), 1))
        concave = _junction(v, f, n, mids + 0.01 * nm, nm, inward)
        here, corners = [], {}
        for (a_, b_, _), cv in zip(bnd, concave):
            kind = "dihedral" if cv else "edge"
            pa, pb = v[a_], v[b_]
            m = max(1, int(math.ceil(np.linalg.norm(pb - pa) / spacing)))
            for s_ in range(1, m):
                here.append((pa + (pb - pa) * s_ / m, f"{part}:{kind}"))
            for vi in (a_, b_):
                corners.setdefault(int(vi), []).append(kind)
        for vi, kinds in corners.items():
            here.append((v[vi], f"{part}:{'trihedral' if kinds.count('dihedral') >= 2 else 'corner'}"))
        # the edge-diffraction floor off the plate's normal: H^2 / (2 pi sin^2 phi) of its two ends, taken at
        # phi = 45 deg and carried by isotropic corner points; the lobe carries the rest of sigma_bar
        iso = min(pl["sigma"], pl["height"] ** 2 / math.pi) * EDGE_FLOOR
        ends = [k for k, (_, label) in enumerate(here) if label.endswith(("corner", "trihedral"))] or [0]
        share = (pl["sigma"] - iso) / float(lobe_mean(pl["lobe"])) / len(here)
        # the lobe points at the radar's elevation: the plate's sigma_bar is its value at that grazing angle
        lobe_axis = pl["horizontal_normal"] * math.cos(grazing_rad) + np.array([0.0, 0.0, math.sin(grazing_rad)])
        for k, (p_, label) in enumerate(here):
            for iso_part in ((False, True) if k in ends else (False,)):
                pos.append(p_)
                rcs.append(iso / len(ends) if iso_part else share)
                lab.append("mast_top" if part == "mast" and abs(p_[2] - zmax) < 1e-6 else label)
                nrm.append(lobe_axis)
                lobe.append(0.0 if iso_part else pl["lobe"])
    if not pos:
        from ..errors import ConfigError

        raise ConfigError(f"{source}: no plate of the hull stands above the waterline")
    return ScattererSet(np.array(pos), np.array(rcs), lab, source=source, normals=np.array(nrm),
                        lobe_exponent=np.array(lobe))


def aspect_rcs(scat, bearings_deg, grazing_rad=0.0):
    """Incoherent (aspect-averaged-phase) RCS [m^2] of a point set against the radar's bearing from the bow [deg]
    (0 bow-on, 90 the starboard beam), radar at grazing ``grazing_rad``: sum over the points of rcs cos^p."""
    b = np.radians(np.asarray(bearings_deg, float))
    u = np.stack([np.cos(b) * math.cos(grazing_rad), -np.sin(b) * math.cos(grazing_rad),
                  np.full(b.shape, math.sin(grazing_rad))], 1)  # towards the radar, body frame (y port)
    if scat.normals is None:
        return np.full(b.shape, float(scat.rcs.sum()))
    c = np.maximum(u @ scat.normals.T, 0.0)
    with np.errstate(divide="ignore"):
        fac = np.where(scat.lobe_exponent[None, :] > 0, c ** scat.lobe_exponent[None, :], 1.0)
    return fac @ scat.rcs
