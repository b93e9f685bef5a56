"""Tracing one pose and turning Sionna's Paths into the backend's columns.

Facts used (Sionna RT 2.2.0): ``Paths.a`` excludes the propagation phase; ``interactions`` marks the sensing event
with :data:`SENSING` (16) and specular reflections with :data:`SPECULAR` (1); ``primitives`` at the sensing depth
is the point index; ``objects`` holds the scene object id of each interaction (``SceneObject.object_id``) and
``primitives`` the face index within that object's mesh (``merge_shapes=False``).

Column keys: ``(kind, point)`` for the four flat-sea kinds (:data:`shipsim.paths.PATH_KINDS`), ``(SCENE_KIND,
point, in surface, out surface)`` for a path with a specular bounce on a shape other than the sea (a pier wall,
another ship) on one or both legs, a surface being (object id, plane group) or (-1, -1) for no bounce: coplanar
faces of a shape are one surface, so a path keeps its column while its bounce point moves across a wall's
triangles. :func:`columns` is plain numpy (tested without Sionna).
"""

from __future__ import annotations

import numpy as np

from ...constants import C0

SENSING, SPECULAR = 16, 1
#: PathTable kind of a path with a bounce on a scene shape other than the sea (:data:`shipsim.paths.PATH_KINDS`)
SCENE_KIND = 4


def trace(st):
    """Trace the current pose of the loaded scene ``st`` (:class:`shipsim.backends.sionna.scene.SceneState`).
    Returns Sionna's Paths as numpy arrays, K the number of candidate paths, D = ``st.max_depth``: ``a`` [K]
    complex, ``tau`` [K] [s], ``inter`` [D, K], ``prim`` [D, K], ``obj`` [D, K] int64, ``vert`` [D, K, 3] [m]
    float64 and, when Sionna gives it, ``valid`` [K] bool."""
    paths = st.solver(st.scene, max_depth=st.max_depth, samples_per_sp=st.samples_per_sp,
                      buffer_size_per_sp=max(16, 4 * st.max_depth), los=True, specular_reflection=True,
                      refraction=False, seed=1)
    a_re, a_im = paths.a
    D = st.max_depth
    out = {"a": (np.asarray(a_re.numpy()) + 1j * np.asarray(a_im.numpy())).reshape(-1),
           "tau": np.asarray(paths.tau.numpy()).reshape(-1),
           "inter": np.asarray(paths.interactions.numpy()).reshape(D, -1),
           "prim": np.asarray(paths.primitives.numpy()).reshape(D, -1),
           "obj": np.asarray(paths.objects.numpy()).reshape(D, -1).astype(np.int64),
           "vert": np.asarray(paths.vertices.numpy(), dtype=np.float64).reshape(D, -1, 3)}
    if "valid" in dir(paths):
        out["valid"] = np.asarray(paths.valid.numpy()).reshape(-1).astype(bool)
    return out


def columns(sol, pts, radar_position, sqrt_rcs, planes, sea_id, sea_analytic):
    """One traced pose -> {column key (module docstring): (complex gain, virtual source of the in-leg [3] [m], of
    the out-leg [3] [m], Sionna's float32 length c*tau [m])}.

    ``sol``: :func:`trace`'s arrays; ``pts`` [N, 3] [m]: the pose's float64 point positions; ``radar_position``
    [3] [m]; ``sqrt_rcs`` [N] [m]: the points' sqrt(RCS); ``planes`` {object id: (normal [F, 3], offset [F],
    plane group [F])} of the static shapes (:func:`shipsim.backends.sionna.scene.face_planes`); ``sea_id``: the
    sea's object id; ``sea_analytic``: the flat-sea kinds 1-3 are left out (the analytic sea gives them; with
    ``sea_paths: traced`` every sea bounce is a column of its kind).

    Every leg of a max_depth <= 3 monostatic path has at most one specular bounce; a bounce at vertex v is
    replaced by the mirror image of the radar in the plane of the face it hit (float64 from the mesh; the
    bisector of the two legs at v where the face is unknown), so a leg's length is |P - V| exactly, in float64,
    for the current or any nearby position P of the point. A duplicate key (never seen) keeps the first.
    """
    n = len(sqrt_rcs)
    rp = np.asarray(radar_position, np.float64)
    inter, prim, vert, obj = sol["inter"], sol["prim"], sol["vert"], sol["obj"]
    D, K = inter.shape
    sens = inter == SENSING
    ds = np.argmax(sens, axis=0)
    depth = np.count_nonzero(inter, axis=0)
    ok = (sens.sum(axis=0) == 1) & np.all((inter == 0) | (inter == SPECULAR) | sens, axis=0)
    ok &= (ds <= 1) & (depth - ds - 1 <= 1)
    valid = sol.get("valid", np.ones(K, bool)) & ok
    idx = prim[ds, np.arange(K)].astype(np.int64)
    valid &= (idx >= 0) & (idx < n)
    k = np.nonzero(valid)[0]
    ds, idx, depth = ds[k], idx[k], depth[k]
    P = pts[idx]
    before = ds == 1  # a bounce before the sensing event (vertex 0)
    after = depth > ds + 1  # a bounce after it (vertex ds + 1)
    va_i = np.minimum(ds + 1, D - 1)

    def image(v, o, f):
        """Mirror images of the radar [m, 3] for bounces at vertices v [m, 3] on object o [m], face f [m]."""
        a = rp[None, :] - v
        b = P - v
        nrm = a / np.linalg.norm(a, axis=1, keepdims=True) + b / np.linalg.norm(b, axis=1, keepdims=True)
        nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
        dist = np.einsum("mi,mi->m", a, nrm)
        for oid, (fn, fd, _) in planes.items():
            m = (o == oid) & (f >= 0) & (f < len(fd))
            if m.any():
                nrm[m] = fn[f[m]]
                dist[m] = rp @ fn[f[m]].T - fd[f[m]]
        return rp[None, :] - 2 * dist[:, None] * nrm

    def surface(o, f):
        pl = planes.get(int(o))
        return (int(o), int(pl[2][f]) if pl is not None and 0 <= f < len(pl[2]) else int(f))

    o_in, f_in = obj[0, k], prim[0, k].astype(np.int64)
    o_out, f_out = obj[va_i, k], prim[va_i, k].astype(np.int64)
    vin = np.repeat(rp[None, :], k.size, axis=0)
    vout = vin.copy()
    if before.any():
        vin[before] = image(vert[0, k], o_in, f_in)[before]
    if after.any():
        vout[after] = image(vert[va_i, k], o_out, f_out)[after]
    out = {}
    a_all, tau = sol["a"], sol["tau"]
    for m in range(k.size):
        on_sea = (not before[m] or o_in[m] == sea_id) and (not after[m] or o_out[m] == sea_id)
        if on_sea:
            kind = int(before[m]) + 2 * int(after[m])
            if kind and sea_analytic:
                continue  # the analytic flat sea gives these
            key = (kind, int(idx[m]))
        else:
            key = (SCENE_KIND, int(idx[m]), surface(o_in[m], f_in[m]) if before[m] else (-1, -1),
                   surface(o_out[m], f_out[m]) if after[m] else (-1, -1))
        if key not in out:
            out[key] = (a_all[k[m]] * sqrt_rcs[idx[m]], vin[m], vout[m], float(tau[k[m]]) * C0)
    return out
