"""``backend: po``: physical optics of the hull mesh, self-shadowing by Mitsuba ray casts, hull-sea multipath.

Per facet f of the subdivided hull (:func:`shipsim.em.po.subdivide`, rule in :mod:`shipsim.em.po`) and per pulse,
four paths by the image method on the calm sea z = 0 (T the radar, T' its image), kind-major as every backend
(:data:`shipsim.paths.PATH_KINDS`):

=================  ===============  ==============  ========================================
kind               incident from    scattered to    gain
=================  ===============  ==============  ========================================
direct             T                T               j p I / (4 pi r_T^2)
sea-point          T' (via sea)     T               Gamma j p I / (4 pi r_T r_T')
point-sea          T                T' (via sea)    Gamma j p I / (4 pi r_T r_T')
sea-point-sea      T'               T'              Gamma^2 j p I / (4 pi r_T'^2)
=================  ===============  ==============  ========================================

with the bistatic PO amplitude of the facet (polarisation factor p, exact triangle integral I, both from
:mod:`shipsim.em.po`), Gamma the sea-water Fresnel coefficient of the other backends at the grazing angle of the
leg to T' (sin psi = (z_f + h) / r_T'), lengths r_in + r_out from the facet's float64 centroid, and Doppler
-(u_in + u_out) . v_f / lambda from the centroid's rigid-body velocity v_f = v_ref + omega x (r_f - r_ref).
The phase of each facet is exact; its echo sits at its centroid's delay (``po.facet_response: centroid``), or, with
``range_strips`` (by default where the centroid rule's facets would exceed 50 000: wide bands), each column is the
facet's nodes at its iso-range cuts with hat-weighted exact strip integrals (:mod:`shipsim.em.po_wideband`), so
the echo carries the facet's own range extent without subdividing it to the resolution.

**Waterline.** In a still sea a facet takes part when its centroid is above the calm plane z = 0. In waves
(``PoseBlock.sea_surface``: the run's own wave field) every facet is clipped at the instantaneous local surface,
every pulse: the surface elevation zeta at the facet (bilinear in the body-frame grid ``WAVE_GRID_M`` on which it
is sampled each pulse, at the posed points (x_B, y_B, 0)) is taken as level across the facet, the heights
h_i = z_i - zeta of its three posed vertices cut it along h = 0, and the PO integral runs over the emerged part
only (:func:`clipped_tri_integral`: one triangle or a quadrilateral as two, phases and areas linear in the cut):
a facet emerges continuously, without the on/off of a centroid test.

**Visibility.** A facet takes part in a leg when it faces the leg's source (n . u > 0, every pulse), its
centroid is above the sea (every pulse; in waves: above the block's lowest sampled surface less the largest facet
edge, the clipping deciding the rest), and a ray from its centroid (offset ``ray_offset_m`` along its normal)
towards the source meets no part of the hull: towards T unbounded, towards T' up to the sea point where the
leg reflects. The ray casts use Mitsuba's ``ray_test`` on the LLVM variant in the **body frame**: the hull's
acceleration structure is built once from the (unsubdivided) mesh, and a pose only changes the ray directions.
Occlusion depends on the pose only through the body-frame directions to T and T', so it is re-cast when either
has turned by more than ``po.recast_deg`` since the last cast (always at the first pulse of a block, and after
``po.recast_max_pulses``): :func:`shipsim.backends.retrace.direction_plan`. Amplitudes, lengths and Doppler are
computed every pulse. The second part of a sea leg (sea point -> radar) is cast too, from the sea point: an
overhang over the sea (a flared bow) blocks it. A block's re-casts are decided first (:meth:`PoBackend.cast_plan`)
and their rays built together and sent to ``ray_test`` in calls of up to :data:`PO_RAYS_PER_CALL`
(:meth:`PoBackend.cast_many`), on the Mitsuba variant of ``po.device`` (LLVM, or CUDA).

**Memory.** A block's paths come in sub-blocks of pulses (:meth:`PoBackend.path_blocks`) sized from its path
columns so that each table stays within :data:`PO_TABLE_BYTES`, whatever the duration; the casts, the columns and
the scatterers' Doppler are the block's, so every pulse's paths are the same whatever the sub-block size.

**Paths and scatterers.** The table holds only the columns (facet, kind) that some cast of the block found
visible (``PathTable.facet`` names the facet of each). Their ``scatterer`` is -1: the point rules of
:func:`shipsim.backends.base.apply_rules` do not apply (PO has its own aspect dependence and waterline). The
per-scatterer Doppler of the run (``doppler_analytic`` [slow_time, scatterer]) is reported for the run's
scatterer set (bounded: by default the 100 points of the LCU 1610, which mark the hull's extremities), as the
free-space Doppler of those points (NaN below the sea): the micro-Doppler envelope the mesh's echo should fill.
"""

from __future__ import annotations

import math
import time
import warnings

import numba as nb
import numpy as np

from ..config import Po as PoOptions
from ..em.po import tri_integral
from ..em.po_wideband import facet_response, fill_nodes
from ..paths import PathTable
from .base import Backend

KIND_LEGS = ((0, 0), (1, 0), (0, 1), (1, 1))  # kind -> (incident source, scattered source): 0 radar, 1 image
#: spacing [m] of the body-frame grid on which the sea surface is sampled each pulse (waves only); the bilinear
#: interpolation error of a component of amplitude a and wavenumber k is below a (k h)^2 / 4 (SS4's energetic
#: waves, k < 0.1 rad/m: < 0.3 % of their amplitude)
WAVE_GRID_M = 1.0


#: memory the PO backend may hold for one block [bytes] (docs/errors.md): its casts (uint8 [pulses, facets, 2]) and
#: at least one pulse of its path table (the table comes in sub-blocks of :data:`PO_TABLE_BYTES`)
PO_MEMORY_BYTES = 6 * 2**30
#: measured time per facet and pulse [s] (27 108 facets, 6.5 ms a pulse end to end; docs/benchmarks.md), for the
#: estimate
PO_SECONDS_PER_FACET_PULSE = 2.4e-7
#: most facets after subdivision: ~0.2 s a pulse, an hour for a 5000-pulse run at the rate above
MAX_PO_FACETS = 1_000_000
#: memory [bytes] the path table of one sub-block of pulses may take (:meth:`PoBackend.path_blocks`): a block's
#: pulses are split so that its [pulses, columns] table of length, gain and Doppler stays within it, whatever the
#: number of path columns (the simulate stage's culling and echo synthesis hold about as much again)
PO_TABLE_BYTES = 24 * 2**20
#: bytes of one path-table cell: float64 length, complex128 gain, float64 Doppler
PO_CELL_BYTES = 32
#: most rays handed to Mitsuba's ``ray_test`` in one call (about 20 MB of float32 rays, indices and Mitsuba's copies)
PO_RAYS_PER_CALL = 1 << 19
#: fraction of a closed hull's facets that face a leg's source (the columns of a block's path table)
PO_VISIBLE_FRACTION = 0.5


def hull_mesh_path(context):
    """The hull mesh file of a context: ``context.hull_mesh``, else the scene's (default: the packaged
    ``lcu1610.ply``)."""
    from ..rt.scenefile import scene_files

    return scene_files(context.scene, context.hull_mesh)[1]


def load_hull(path):
    """(vertices [V, 3] [m], faces [F, 3], notes) of a hull mesh file, checked
    (:func:`shipsim.ship.mesh.check_hull`)."""
    from ..ship.mesh import check_hull, read_hull_mesh

    v, f = read_hull_mesh(path)
    return check_hull(path, v, f)


# -- the per-pulse kernel ---------------------------------------------------------------------------------------
@nb.njit(cache=True, inline="always")
def _pol(kx, ky, kz, horizontal):
    hx, hy = -ky, kx
    nh = math.sqrt(hx * hx + hy * hy)
    if nh > 1e-12:
        hx /= nh
        hy /= nh
    else:
        hx, hy = 1.0, 0.0
    if horizontal:
        return hx, hy, 0.0
    # e_V = e_H x k
    return hy * kz, -hx * kz, hx * ky - hy * kx


@nb.njit(cache=True, inline="always")
def _fresnel(eps, sin_psi, horizontal):
    """shipsim.sea.water.fresnel_reflection for one grazing angle (same formula and branch)."""
    q = np.sqrt((eps - 1.0) + sin_psi * sin_psi + 0j)
    if q.imag > 0:
        q = -q
    a = (sin_psi + 0j) if horizontal else eps * sin_psi
    den = a + q
    if den == 0:
        return 0j
    return (a - q) / den


@nb.njit(cache=True, inline="always")
def clipped_tri_integral(p0, p1, p2, h0, h1, h2, area):
    """\\int exp(j q.(r - c)) dS over the part of a triangle where the height h >= 0 (h linear over it, h_m at the
    vertices [m]), from the vertex phases p_m = q.(v_m - c) [rad] and the triangle's area [m^2]: the emerged
    triangle (one vertex above) or quadrilateral as two triangles (two above), vertices, phases and areas linear
    along the cut edges. All three above: the whole triangle; none: 0."""
    n_up = (h0 > 0.0) + (h1 > 0.0) + (h2 > 0.0)
    if n_up == 3:
        return tri_integral(p0, p1, p2, area)
    if n_up == 0:
        return 0j
    # rotate so that vertex a is the odd one: alone above (n_up 1) or alone below (n_up 2)
    if (h0 > 0.0) == (n_up == 1):
        pa, pb, pc, ha, hb, hc = p0, p1, p2, h0, h1, h2
    elif (h1 > 0.0) == (n_up == 1):
        pa, pb, pc, ha, hb, hc = p1, p2, p0, h1, h2, h0
    else:
        pa, pb, pc, ha, hb, hc = p2, p0, p1, h2, h0, h1
    tb = ha / (ha - hb)  # fraction from a towards b where h = 0
    tc = ha / (ha - hc)
    pab = pa + tb * (pb - pa)
    pac = pa + tc * (pc - pa)
    if n_up == 1:  # the emerged triangle a, ab, ac
        return tri_integral(pa, pab, pac, area * tb * tc)
    # a below: the emerged quadrilateral b, c, ac, ab = triangles (b, c, ac) and (b, ac, ab)
    return (tri_integral(pb, pc, pac, area * (1.0 - tc)) + tri_integral(pb, pac, pab, area * tc * (1.0 - tb)))


@nb.njit(cache=True, parallel=True)
def _po_kernel(ref, R, vref, w, cB, nB, off, area, src, col_f, col_k, cast_id, vis, lam, horizontal, eps_sea,
               fresnel_hull, eps_hull, L, G, D, wavy, Z, gidx, gw, strips, nstart, nnode, wst, Ls, Gs, Ds):
    # strips (po.facet_response range_strips): column c's paths are the node columns nstart[c] + [0, nnode[c]) of
    # Ls, Gs, Ds (shipsim.em.po_wideband.fill_nodes, strips at most wst [m] wide); L, G, D are not written
    npul = ref.shape[0]
    ncol = col_f.shape[0]
    k = 2.0 * math.pi / lam
    h = src[0, 2]
    inv4pi = 1.0 / (4.0 * math.pi)
    nf = cB.shape[0]
    for p in nb.prange(npul):
        Rp = R[p]
        ci = cast_id[p]
        # what the kinds of a facet share within a pulse, computed once: kinds 1 and 2 have the same q, visibility
        # and clipping, so the same integral (bit 1 of ``have``); every sea leg of a facet the same grazing angle,
        # so the same sea Fresnel coefficient (bit 2)
        Isave = np.empty(nf, np.complex128)
        Gsave = np.empty(nf, np.complex128)
        have = np.zeros(nf, np.uint8)
        for c in range(ncol):
            f = col_f[c]
            kind = col_k[c]
            si = 1 if (kind == 1 or kind == 3) else 0
            so = 1 if (kind == 2 or kind == 3) else 0
            G[p, c] = 0j
            D[p, c] = np.nan
            # pose: centroid, velocity, normal
            bx, by, bz = cB[f, 0], cB[f, 1], cB[f, 2]
            rx = Rp[0, 0] * bx + Rp[0, 1] * by + Rp[0, 2] * bz
            ry = Rp[1, 0] * bx + Rp[1, 1] * by + Rp[1, 2] * bz
            rz = Rp[2, 0] * bx + Rp[2, 1] * by + Rp[2, 2] * bz
            cx, cy, cz = ref[p, 0] + rx, ref[p, 1] + ry, ref[p, 2] + rz
            vx = vref[p, 0] + w[p, 1] * rz - w[p, 2] * ry
            vy = vref[p, 1] + w[p, 2] * rx - w[p, 0] * rz
            vz = vref[p, 2] + w[p, 0] * ry - w[p, 1] * rx
            # legs
            ix, iy, iz = cx - src[si, 0], cy - src[si, 1], cz - src[si, 2]
            r_in = math.sqrt(ix * ix + iy * iy + iz * iz)
            ix, iy, iz = ix / r_in, iy / r_in, iz / r_in
            ox, oy, oz = cx - src[so, 0], cy - src[so, 1], cz - src[so, 2]
            r_out = math.sqrt(ox * ox + oy * oy + oz * oz)
            ox, oy, oz = ox / r_out, oy / r_out, oz / r_out
            L[p, c] = r_in + r_out
            if strips:
                for j in range(nstart[c], nstart[c] + nnode[c]):
                    Ls[p, j], Gs[p, j], Ds[p, j] = r_in + r_out, 0j, np.nan
            if vis[ci, f, si] == 0 or vis[ci, f, so] == 0:
                continue
            h0 = h1 = h2 = 1.0
            if wavy:  # heights of the posed vertices above the local surface (module docstring, Waterline)
                zeta = (gw[f, 0] * Z[p, gidx[f, 0]] + gw[f, 1] * Z[p, gidx[f, 1]] + gw[f, 2] * Z[p, gidx[f, 2]]
                        + gw[f, 3] * Z[p, gidx[f, 3]])
                h0 = cz - zeta + Rp[2, 0] * off[f, 0, 0] + Rp[2, 1] * off[f, 0, 1] + Rp[2, 2] * off[f, 0, 2]
                h1 = cz - zeta + Rp[2, 0] * off[f, 1, 0] + Rp[2, 1] * off[f, 1, 1] + Rp[2, 2] * off[f, 1, 2]
                h2 = cz - zeta + Rp[2, 0] * off[f, 2, 0] + Rp[2, 1] * off[f, 2, 1] + Rp[2, 2] * off[f, 2, 2]
                if h0 <= 0.0 and h1 <= 0.0 and h2 <= 0.0:
                    continue
            elif cz < 0.0:
                continue
            nx = Rp[0, 0] * nB[f, 0] + Rp[0, 1] * nB[f, 1] + Rp[0, 2] * nB[f, 2]
            ny = Rp[1, 0] * nB[f, 0] + Rp[1, 1] * nB[f, 1] + Rp[1, 2] * nB[f, 2]
            nz = Rp[2, 0] * nB[f, 0] + Rp[2, 1] * nB[f, 1] + Rp[2, 2] * nB[f, 2]
            nk = nx * ix + ny * iy + nz * iz  # n . k_i (k_i = u_in)
            ns = -(nx * ox + ny * oy + nz * oz)  # n . s (s = -u_out)
            if nk >= 0.0 or ns <= 0.0:
                continue
            # q = k (s - k_i) = -k (u_out + u_in), in the body frame: R^T q
            qx, qy, qz = -k * (ox + ix), -k * (oy + iy), -k * (oz + iz)
            qbx = Rp[0, 0] * qx + Rp[1, 0] * qy + Rp[2, 0] * qz
            qby = Rp[0, 1] * qx + Rp[1, 1] * qy + Rp[2, 1] * qz
            qbz = Rp[0, 2] * qx + Rp[1, 2] * qy + Rp[2, 2] * qz
            p0 = qbx * off[f, 0, 0] + qby * off[f, 0, 1] + qbz * off[f, 0, 2]
            p1 = qbx * off[f, 1, 0] + qby * off[f, 1, 1] + qbz * off[f, 1, 2]
            p2 = qbx * off[f, 2, 0] + qby * off[f, 2, 1] + qbz * off[f, 2, 2]
            if strips:  # the facet's integral is its nodes' (fill_nodes, below)
                I = 1.0 + 0j
            elif kind == 2 and have[f] & 1:
                I = Isave[f]
            elif wavy:
                I = clipped_tri_integral(p0, p1, p2, h0, h1, h2, area[f])
            else:
                I = tri_integral(p0, p1, p2, area[f])
            if kind == 1:
                Isave[f] = I
                have[f] |= 1
            ex, ey, ez = _pol(ix, iy, iz, horizontal)
            rxp, ryp, rzp = _pol(ox, oy, oz, horizontal)  # e_r = e_pol(-s) = e_pol(u_out)
            ne = nx * ex + ny * ey + nz * ez
            Vx, Vy, Vz = ix * ne - ex * nk, iy * ne - ey * nk, iz * ne - ez * nk
            pf = rxp * Vx + ryp * Vy + rzp * Vz
            g = 1j * pf * I * inv4pi / (r_in * r_out)
            if si == 1 or so == 1:  # the leg(s) via the sea: r_in or r_out is the distance to the image
                if not have[f] & 2:
                    Gsave[f] = _fresnel(eps_sea, (cz + h) / (r_in if si == 1 else r_out), horizontal)
                    have[f] |= 2
                if si == 1:
                    g *= Gsave[f]
                if so == 1:
                    g *= Gsave[f]
            if fresnel_hull:
                # TE / TM split of e_i about the facet's plane of incidence (shipsim.em.po.pec_fresnel_factor)
                tx, ty, tz = iy * nz - iz * ny, iz * nx - ix * nz, ix * ny - iy * nx
                nt = math.sqrt(tx * tx + ty * ty + tz * tz)
                if nt > 1e-12:
                    cte = (ex * tx + ey * ty + ez * tz) / nt
                else:
                    hx, hy, hz = _pol(ix, iy, iz, True)
                    cte = ex * hx + ey * hy + ez * hz
                sp = min(1.0, -nk)
                g *= cte * cte * -_fresnel(eps_hull, sp, True) + (1.0 - cte * cte) * _fresnel(eps_hull, sp, False)
            if strips:
                fill_nodes(p0, p1, p2, h0, h1, h2, area[f], k, wst, nnode[c], g, r_in + r_out,
                           -((ix + ox) * vx + (iy + oy) * vy + (iz + oz) * vz) / lam, Ls[p], Gs[p], Ds[p], nstart[c])
                continue
            G[p, c] = g
            D[p, c] = -((ix + ox) * vx + (iy + oy) * vy + (iz + oz) * vz) / lam
    return L, G, D


@nb.njit(cache=True, parallel=True)
def _ray_flags(ref, R, cB, nB, src, nleg, zthr, flag, count):
    """Which facets cast a shadow ray, for the poses ``ref`` [n, 3] [m], ``R`` [n, 3, 3]: ``flag`` [n, F, nleg]
    1 where the posed centroid is above ``zthr`` [m] and the facet faces source ``leg`` (the body-frame vector
    R^T (src - ref) - c_B to it has a positive part along the normal); ``count`` [n] the rays of each pose."""
    F = cB.shape[0]
    for p in nb.prange(ref.shape[0]):
        k = 0
        for leg in range(nleg):
            sx, sy, sz = src[leg, 0] - ref[p, 0], src[leg, 1] - ref[p, 1], src[leg, 2] - ref[p, 2]
            bx = R[p, 0, 0] * sx + R[p, 1, 0] * sy + R[p, 2, 0] * sz
            by = R[p, 0, 1] * sx + R[p, 1, 1] * sy + R[p, 2, 1] * sz
            bz = R[p, 0, 2] * sx + R[p, 1, 2] * sy + R[p, 2, 2] * sz
            for f in range(F):
                cz = ref[p, 2] + (R[p, 2, 0] * cB[f, 0] + R[p, 2, 1] * cB[f, 1] + R[p, 2, 2] * cB[f, 2])
                face = ((bx - cB[f, 0]) * nB[f, 0] + (by - cB[f, 1]) * nB[f, 1] + (bz - cB[f, 2]) * nB[f, 2])
                ok = cz > zthr and face > 0.0
                flag[p, f, leg] = ok
                k += ok
        count[p] = k


@nb.njit(cache=True, inline="always")
def _ray(ref, R, cB, src, p, f, leg):
    """Posed centroid height c_z [m], the body-frame unit direction from the centroid towards source ``leg``, its
    earth z part u_z, its distance r [m], for pose ``p`` and facet ``f``."""
    sx, sy, sz = src[leg, 0] - ref[p, 0], src[leg, 1] - ref[p, 1], src[leg, 2] - ref[p, 2]
    dx = R[p, 0, 0] * sx + R[p, 1, 0] * sy + R[p, 2, 0] * sz - cB[f, 0]
    dy = R[p, 0, 1] * sx + R[p, 1, 1] * sy + R[p, 2, 1] * sz - cB[f, 1]
    dz = R[p, 0, 2] * sx + R[p, 1, 2] * sy + R[p, 2, 2] * sz - cB[f, 2]
    r = math.sqrt(dx * dx + dy * dy + dz * dz)
    cz = ref[p, 2] + (R[p, 2, 0] * cB[f, 0] + R[p, 2, 1] * cB[f, 1] + R[p, 2, 2] * cB[f, 2])
    return cz, dx / r, dy / r, dz / r, (src[leg, 2] - cz) / r, r


@nb.njit(cache=True, parallel=True)
def _first_rays(ref, R, cB, nB, src, nleg, offset, flag, start, o, d, mt, idx):
    """The first half of the flagged shadow rays (:func:`_ray_flags`; pose p's from ``start`` [p]), body frame,
    float32 into ``o``, ``d`` [3, m], ``mt`` [m] (leg 0 unbounded, leg 1 to the sea point where the ray meets
    z = 0); ``idx`` [m] = (pose F + facet) nleg + leg."""
    F = cB.shape[0]
    for p in nb.prange(ref.shape[0]):
        k = start[p]
        for f in range(F):
            for leg in range(nleg):
                if not flag[p, f, leg]:
                    continue
                cz, bx, by, bz, uz, r = _ray(ref, R, cB, src, p, f, leg)
                o[0, k] = cB[f, 0] + offset * nB[f, 0]
                o[1, k] = cB[f, 1] + offset * nB[f, 1]
                o[2, k] = cB[f, 2] + offset * nB[f, 2]
                d[0, k], d[1, k], d[2, k] = bx, by, bz
                if leg == 0:
                    mt[k] = 3.0e38
                else:  # up to the sea point: the ray descends from height c_z at rate -u_z
                    mt[k] = min(3.0e38, max(cz, 0.0) / max(-uz, 1e-300))
                idx[k] = (p * F + f) * nleg + leg
                k += 1


@nb.njit(cache=True)
def _second_rays(ref, R, cB, nB, src, offset, idx, hit, o, d, mt, sea):
    """The second half of the sea legs the first half left clear (``idx``, ``hit`` [m] of :func:`_first_rays`,
    nleg 2): from the sea point along the reflected direction towards the radar, float32 into ``o``, ``d``
    [3, m], ``mt`` [m]; their indices into ``sea``. Returns their number."""
    F = cB.shape[0]
    k = 0
    for i in range(idx.size):
        if hit[i] or idx[i] % 2 == 0:
            continue
        p, rest = divmod(idx[i], 2 * F)
        f = rest // 2
        cz, bx, by, bz, uz, r = _ray(ref, R, cB, src, p, f, 1)
        t = max(cz, 0.0) / max(-uz, 1e-300)
        # body frame: R^T of the reflected direction u - 2 u_z z
        vx, vy, vz = bx - 2.0 * uz * R[p, 2, 0], by - 2.0 * uz * R[p, 2, 1], bz - 2.0 * uz * R[p, 2, 2]
        o[0, k] = cB[f, 0] + offset * nB[f, 0] + t * bx + offset * vx
        o[1, k] = cB[f, 1] + offset * nB[f, 1] + t * by + offset * vy
        o[2, k] = cB[f, 2] + offset * nB[f, 2] + t * bz + offset * vz
        d[0, k], d[1, k], d[2, k] = vx, vy, vz
        mt[k] = min(3.0e38, max(r - t, 0.0))
        sea[k] = idx[i]
        k += 1
    return k


@nb.njit(cache=True)
def _mark(vis, a, nleg, idx, hit, sea, hit2):
    """vis[a + pose, facet, leg] = 1 for the clear rays: a first half not hit (leg 0; leg 1 only without a second
    half, nleg 1) and the sea legs whose second half ``sea`` is not hit either."""
    F = vis.shape[1]
    for i in range(idx.size):
        if not hit[i] and (nleg == 1 or idx[i] % 2 == 0):
            p, rest = divmod(idx[i], F * nleg)
            vis[a + p, rest // nleg, rest % nleg] = 1
    for i in range(sea.size):
        if not hit2[i]:
            p, rest = divmod(sea[i], 2 * F)
            vis[a + p, rest // 2, 1] = 1


class PoBackend(Backend):
    """Physical optics of the hull mesh (module docstring). Options: :class:`shipsim.config.Po`
    (``context.options``; defaults when None). ``stats``: casts, rays, seconds in casting and in the kernel."""

    name = "po"
    description = "the hull mesh by physical optics, self-shadowing by Mitsuba ray casts, hull-sea paths"
    options_model = PoOptions
    requires = ("mitsuba", "drjit")

    @classmethod
    def check(cls, context):
        """Plan-time checks (``shipsim validate``): the hull mesh is readable and sound, and its work fits: the
        facets after subdivision (counted with a bound, :func:`shipsim.em.po.subdivided_count`) are at most
        :data:`MAX_PO_FACETS` (the time) and their block state must hold in :data:`PO_MEMORY_BYTES`: a block's
        casts (2 bytes per facet and pulse) and one pulse of its path table (32 bytes per facing facet and path
        kind; the table itself comes in sub-blocks of :data:`PO_TABLE_BYTES`, :meth:`path_blocks`); a mesh
        declaring more faces than that is refused from its header, before it is read. The estimated time (about
        :data:`PO_SECONDS_PER_FACET_PULSE` per facet and pulse) is in the message."""
        from ..em.po import subdivided_count
        from ..errors import ConfigError
        from .base import BLOCK_PULSES
        from ..ship.mesh import mesh_counts

        o = context.options if context.options is not None else PoOptions()
        if o.device != "cpu":  # po.device: cuda without CUDA is refused here, before the first pulse
            from ..rt.llvm import RAY_VARIANTS, cuda_status, ray_variant

            if ray_variant(o.device) != RAY_VARIANTS["cuda"]:
                warnings.warn(f"po.device: auto: {cuda_status()[1]}; the shadow rays are traced on the CPU",
                              stacklevel=2)
        path = hull_mesh_path(context)
        kinds = 4 if (bool(context.sea.reflect) and bool(o.sea_paths)) else 1
        # a block holds its casts (2 bytes per facet and pulse) and at least one pulse of its path table (the
        # facets facing the legs: about half of a closed hull's, times the kinds); the table comes in sub-blocks
        per_facet = 2 * BLOCK_PULSES + PO_CELL_BYTES * kinds * PO_VISIBLE_FRACTION
        max_facets = int(min(MAX_PO_FACETS, PO_MEMORY_BYTES // per_facet))
        why = (f"at most {max_facets} facets: {MAX_PO_FACETS} for the time (about {PO_SECONDS_PER_FACET_PULSE:g} s "
               f"per facet and pulse), and {PO_MEMORY_BYTES / 2**30:g} GiB for a block's casts and one pulse of its "
               f"paths ({BLOCK_PULSES} pulses x 2 bytes + {kinds} path kind(s) x 32 bytes per facing facet)")
        key = "ship.hull_mesh" if context.hull_mesh is not None else "scene"
        _, nf = mesh_counts(path)
        if nf > max_facets:
            raise ConfigError(f"{key}: {path}: {nf} faces would need about {nf * per_facet / 2**30:.3g} GiB a block "
                              f"and {nf * PO_SECONDS_PER_FACET_PULSE:.3g} s a pulse ({why}); use a coarser mesh")
        v, f, notes = load_hull(path)
        mode, h, _ = facet_response(o, context.radar.bandwidth, v, f)
        if subdivided_count(v, f, h, max_facets) > max_facets:
            what = "po.max_facet_m" if o.max_facet_m is not None else (
                "po.max_facet_m (default c / (4 B))" if mode == "centroid" else "po.max_facet_m (default with "
                "range_strips: max(0.75 m, c / (4 B)))")
            alt = ", po.facet_response: range_strips (facets need not resolve the range)" if mode == "centroid" else ""
            raise ConfigError(f"{what}: {h:.4g} m cuts the hull into more than {max_facets} facets ({why}); use a "
                              f"larger po.max_facet_m{alt} or a smaller hull")
        for note in notes:
            warnings.warn(note, stacklevel=2)

    @classmethod
    def memory_bytes(cls, context, block_pulses):
        """The most a block holds [bytes]: a sub-block's path table (:data:`PO_TABLE_BYTES`) and the simulate
        stage's culling and echo copies of it (twice as much again), the block's casts (uint8 [casts, facets, 2],
        at most one cast a pulse) and one call's rays (:data:`PO_RAYS_PER_CALL` of 36 bytes: float32 origin,
        direction, length, int64 index, and Mitsuba's copy). Bounded whatever the duration; facets counted as in
        :meth:`check`."""
        from ..em.po import subdivided_count

        o = context.options if context.options is not None else PoOptions()
        v, f, _ = load_hull(hull_mesh_path(context))
        h = facet_response(o, context.radar.bandwidth, v, f)[1]
        nf = subdivided_count(v, f, h, MAX_PO_FACETS)
        return int(3 * PO_TABLE_BYTES + block_pulses * nf * 2 + PO_RAYS_PER_CALL * (36 + 28))

    def __init__(self, context, recast_deg=None):
        from ..em.po import facets, subdivide

        super().__init__(context)
        o = context.options if context.options is not None else PoOptions()
        if not isinstance(o, PoOptions):
            raise TypeError(f"context.options: the po backend takes shipsim.config.Po options, got {type(o).__name__}")
        self.options = o
        self.radar = context.radar
        self.sea = context.sea
        self.scat = context.scatterers
        self.path = hull_mesh_path(context)
        self.vertices, self.faces, self.notes = load_hull(self.path)  # the notes are plan-time notices (check)
        # po.facet_response: centroid or range_strips, the facets' longest edge [m], the widest strip [m, two-way]
        self.facet_mode, self.max_edge, self.strip_w = facet_response(o, self.radar.bandwidth, self.vertices,
                                                                      self.faces)
        tri, self.parent = subdivide(self.vertices, self.faces, self.max_edge)
        v = tri.reshape(-1, 3)
        self.cB, self.nB, self.area, self.off = facets(v, np.arange(len(v)).reshape(-1, 3))
        self.num_facets = len(self.area)
        self.recast = math.radians(o.recast_deg if recast_deg is None else recast_deg)
        self.recast_max = int(o.recast_max_pulses)
        self.reflect = bool(self.sea.reflect) and bool(o.sea_paths)
        rp = np.asarray(self.radar.position, float)
        self.src = np.stack([rp, self.sea.image(rp)])
        self.horizontal = str(self.sea.polarization).upper() == "H"
        self.fresnel_hull = o.material == "fresnel"
        if self.fresnel_hull:
            from ..sea.water import sea_permittivity

            self.eps_hull = complex(sea_permittivity(self.radar.carrier, o.permittivity, o.conductivity_s_m))
        else:
            self.eps_hull = complex(1.0, 0.0)
        self.offset = float(o.ray_offset_m)
        from ..rt.llvm import RAY_VARIANTS, ray_variant

        #: the Mitsuba variant of the shadow rays (po.device): LLVM on the CPU, or CUDA
        self.variant = RAY_VARIANTS["cpu"] if o.device == "cpu" else ray_variant(o.device)
        self._wave_grid = None  # built on the first block in waves (:meth:`wave_grid`)
        self._scene = None
        self._warned = False
        self.stats = {"casts": 0, "rays": 0, "cast_s": 0.0, "kernel_s": 0.0, "pulses": 0, "columns": 0}

    def wave_grid(self):
        """(grid [G, 3] [m], gidx [F, 4], gw [F, 4]): the body-frame grid (x_B, y_B, 0) over the hull's plan, spacing
        WAVE_GRID_M (at most 400 x 400 points), on which a wavy sea is sampled each pulse, and each facet's bilinear
        indices and weights in it (its centroid's x_B, y_B)."""
        if self._wave_grid is None:
            lo, hi = self.vertices[:, :2].min(axis=0), self.vertices[:, :2].max(axis=0)
            nx, ny = (min(400, max(2, int(math.ceil((hi[i] - lo[i]) / WAVE_GRID_M)) + 1)) for i in range(2))
            gx, gy = np.linspace(lo[0], hi[0], nx), np.linspace(lo[1], hi[1], ny)
            grid = np.stack([np.repeat(gx, ny), np.tile(gy, nx), np.zeros(nx * ny)], axis=1)
            fx = np.clip((self.cB[:, 0] - lo[0]) / max(gx[1] - gx[0], 1e-12), 0, nx - 1 - 1e-9)
            fy = np.clip((self.cB[:, 1] - lo[1]) / max(gy[1] - gy[0], 1e-12), 0, ny - 1 - 1e-9)
            i, j = fx.astype(np.int64), fy.astype(np.int64)
            u, v = fx - i, fy - j
            gidx = np.stack([i * ny + j, (i + 1) * ny + j, i * ny + j + 1, (i + 1) * ny + j + 1], axis=1)
            gw = np.stack([(1 - u) * (1 - v), u * (1 - v), (1 - u) * v, u * v], axis=1)
            self._wave_grid = (grid, gidx, gw)
        return self._wave_grid

    # -- ray casting --------------------------------------------------------------------------------------------
    def _hull_scene(self):
        """The Mitsuba scene of the unsubdivided hull (body frame), built on first use."""
        if self._scene is None:
            from ..rt.mesh import ray_scene

            self._scene = ray_scene({"hull": (self.vertices, self.faces)}, self.variant)
        return self._scene

    def occluded(self, origins, directions, maxt):
        """Mitsuba ``ray_test`` in the body frame: bool [n], True where a ray from ``origins`` [n, 3] [m] along
        the unit ``directions`` [n, 3] meets the hull within ``maxt`` [n] [m]."""
        n = len(origins)
        if n == 0:
            return np.zeros(0, bool)
        from ..rt.mesh import ray_test

        hit = ray_test(self._hull_scene(), origins, directions, np.minimum(maxt, 3.0e38), self.variant)
        self.stats["rays"] += n
        return hit

    def cast(self, ref, R, zmin=None):
        """Visibility of every facet's two legs for one pose: uint8 [F, 2] (:meth:`cast_many` of one pose)."""
        return self.cast_many(np.asarray(ref, float)[None], np.asarray(R, float)[None], zmin)[0]

    def cast_many(self, ref, R, zmin=None):
        """Visibility of every facet's two legs for the poses ``ref`` [n, 3] [m], ``R`` [n, 3, 3]: uint8
        [n, F, 2] (leg 0 to the radar, 1 to its image): facing the source, centroid above the sea, and no hull on
        the ray (module docstring; for leg 1 both halves, facet -> sea point and sea point -> radar). ``zmin``
        [m]: in waves, the lowest sea surface of the block (a facet above it less the largest facet edge may
        emerge).

        The rays of many poses go to Mitsuba together (:data:`PO_RAYS_PER_CALL` at most a call: the first halves
        of both legs in one call, then the second halves of the sea legs the first left clear), built by a numba
        kernel from the back-facing and submerged test, so a block's casts cost about its rays at ``ray_test``'s
        rate rather than a numpy pass and a Dr.Jit round trip per pose."""
        t0 = time.perf_counter()
        ref = np.ascontiguousarray(ref, float)
        R = np.ascontiguousarray(R, float)
        n, F = ref.shape[0], self.num_facets
        nleg = 2 if self.reflect else 1
        zthr = 0.0 if zmin is None else float(zmin) - self.max_edge
        vis = np.zeros((n, F, 2), np.uint8)
        group = max(1, PO_RAYS_PER_CALL // (F * nleg))
        for a in range(0, n, group):
            b = min(n, a + group)
            flag = np.empty((b - a, F, nleg), np.uint8)
            count = np.empty(b - a, np.int64)
            _ray_flags(ref[a:b], R[a:b], self.cB, self.nB, self.src, nleg, zthr, flag, count)
            start = np.concatenate([[0], np.cumsum(count)[:-1]]).astype(np.int64)
            m = int(count.sum())
            o, d, mt = np.empty((3, m), np.float32), np.empty((3, m), np.float32), np.empty(m, np.float32)
            idx = np.empty(m, np.int64)
            _first_rays(ref[a:b], R[a:b], self.cB, self.nB, self.src, nleg, self.offset, flag, start, o, d, mt, idx)
            hit = self.occluded_f32(o, d, mt)
            sea = np.empty(m if nleg == 2 else 0, np.int64)
            k2 = 0
            if nleg == 2:  # the second half of the clear sea legs, sea point -> radar (an overhang blocks it)
                k2 = _second_rays(ref[a:b], R[a:b], self.cB, self.nB, self.src, self.offset, idx, hit, o, d, mt,
                                  sea)
            hit2 = self.occluded_f32(o[:, :k2], d[:, :k2], mt[:k2])
            _mark(vis, a, nleg, idx, hit, sea[:k2], hit2)
        self.stats["casts"] += n
        self.stats["cast_s"] += time.perf_counter() - t0
        return vis

    def occluded_f32(self, o, d, maxt):
        """:meth:`occluded` of float32 rays given as [3, n] origins and directions and [n] lengths."""
        n = maxt.size
        if n == 0:
            return np.zeros(0, bool)
        from ..rt.mesh import ray_test_f32

        hit = ray_test_f32(self._hull_scene(), o, d, maxt, self.variant)
        self.stats["rays"] += n
        return hit

    def cast_plan(self, ref, R):
        """Which pulses of a block to re-cast [P] bool (:func:`shipsim.backends.retrace.direction_plan`)."""
        from .retrace import direction_plan

        nleg = 2 if self.reflect else 1
        d = self.src[None, :nleg, :] - ref[:, None, :]
        d /= np.linalg.norm(d, axis=2, keepdims=True)
        dB = np.einsum("psi,pij->psj", d, R)  # R^T d
        return direction_plan(dB, self.recast, self.recast_max)

    # -- the paths ----------------------------------------------------------------------------------------------
    def sub_block_pulses(self, num_columns):
        """Pulses of a sub-block [-] for a block of ``num_columns`` path columns: as many as keep its path table
        (length, gain, Doppler: :data:`PO_CELL_BYTES` a cell) within :data:`PO_TABLE_BYTES`, at least 1."""
        return max(1, PO_TABLE_BYTES // (PO_CELL_BYTES * max(1, int(num_columns))))

    def paths(self, block):
        """Paths of a :class:`shipsim.backends.base.PoseBlock` (module docstring), the whole block in one table."""
        state = self._prepare(block)
        return self._table(state, 0, block.num_pulses)

    def path_blocks(self, block):
        """The block's paths as consecutive sub-blocks of pulses, (start, stop, :class:`PathTable`), each table
        within :data:`PO_TABLE_BYTES` (:meth:`sub_block_pulses`): the casts, the column set and the scatterers'
        Doppler are the whole block's, so each pulse's paths are those :meth:`paths` gives it, bit for bit."""
        state = self._prepare(block)
        n = block.num_pulses
        step = self.sub_block_pulses(state["nodes"] if "nodes" in state else state["col_f"].size)
        for a in range(0, n, step):
            b = min(n, a + step)
            yield a, b, self._table(state, a, b)

    def _prepare(self, block):
        """What the whole block shares: its poses, sea surface, casts, path columns, scatterers' Doppler."""
        from .base import angular_velocity_of
        from .free_space import free_space_paths

        ref = np.ascontiguousarray(block.reference, float)
        R = np.ascontiguousarray(block.rotation, float)
        vref = np.ascontiguousarray(block.reference_velocity, float)
        w = np.ascontiguousarray(angular_velocity_of(block), float)
        npul = ref.shape[0]
        if not self._warned:
            self._warned = True
            from ..em.po import fraunhofer_max_edge

            rmin = float(np.min(np.linalg.norm(ref - self.src[0][None, :], axis=1)))
            dmax = fraunhofer_max_edge(self.radar.wavelength, rmin)
            if self.max_edge > dmax:
                warnings.warn(f"po.max_facet_m: facets up to {self.max_edge:.3g} m are beyond the plane-wave limit "
                              f"{dmax:.3g} m at range {rmin:.0f} m (k D^2 / R <= pi/8); lower po.max_facet_m",
                              stacklevel=2)
        wavy = block.sea_surface is not None
        if wavy:  # the sea surface at the posed grid points, every pulse [P, G]
            from ..ship.kinematics import _rotate

            grid, gidx, gw = self.wave_grid()
            gp = ref[:, None, :] + _rotate(R, grid)
            Z = np.ascontiguousarray(block.sea_surface.elevation(gp[..., 0], gp[..., 1]))
            zmin = float(Z.min())
        else:
            Z, zmin = np.zeros((npul, 1)), None
            gidx, gw = np.zeros((self.num_facets, 4), np.int64), np.zeros((self.num_facets, 4))
        plan = self.cast_plan(ref, R)
        cast_pulses = np.nonzero(plan)[0]
        vis = self.cast_many(ref[cast_pulses], R[cast_pulses], zmin)  # [ncast, F, 2]
        cast_id = (np.cumsum(plan) - 1).astype(np.int64)
        # the columns some cast saw: kind-major, facet order within a kind
        anyv = vis.max(axis=0)  # [F, 2]
        kinds = range(4) if self.reflect else range(1)
        col_f, col_k = [], []
        for kd in kinds:
            si, so = KIND_LEGS[kd]
            f = np.nonzero(np.any(vis[:, :, si] & vis[:, :, so], axis=0) if si != so else anyv[:, si])[0]
            col_f.append(f)
            col_k.append(np.full(f.size, kd))
        col_f = np.concatenate(col_f).astype(np.int64)
        col_k = np.concatenate(col_k).astype(np.int64)
        # the scatterer set's Doppler (free-space, NaN below the sea; in waves where the point rules give it no
        # echo: waterline factor 0 above the local surface, as apply_rules does for the point backends)
        fs = free_space_paths(block.t, block.positions, block.velocities, np.ones(block.positions.shape[1]),
                              self.radar.position, self.radar.wavelength)
        if block.wave_elevation is None:
            wet = block.positions[..., 2] < 0.0
        else:
            from .base import waterline_factor

            wet = waterline_factor(block.positions[..., 2] - block.wave_elevation, block.waterline_sigma) == 0.0
        sdop = np.where(wet, np.nan, fs.doppler)
        self.stats["pulses"] += npul
        self.stats["columns"] += col_f.size
        st = dict(t=np.asarray(block.t), ref=ref, R=R, vref=vref, w=w, wavy=wavy, Z=Z, gidx=gidx, gw=gw,
                  vis=vis, cast_id=cast_id, ncast=int(cast_pulses.size), col_f=col_f, col_k=col_k, sdop=sdop)
        if self.facet_mode == "range_strips":  # each column's node columns (shipsim.em.po_wideband)
            from ..em.po_wideband import block_nodes

            nnode = block_nodes(ref, R, self.src, self.off, col_f, col_k, KIND_LEGS, self.strip_w)
            st.update(nnode=nnode, nstart=np.concatenate([[0], np.cumsum(nnode)[:-1]]).astype(np.int64),
                      nodes=int(nnode.sum()))
            self.stats["nodes"] = self.stats.get("nodes", 0) + st["nodes"]
        return st

    def _table(self, st, a, b):
        """The :class:`PathTable` of pulses ``a``:``b`` of a block prepared by :meth:`_prepare`."""
        col_f, col_k = st["col_f"], st["col_k"]
        ncol = col_f.size
        t0 = time.perf_counter()
        L = np.empty((b - a, ncol))
        G = np.empty((b - a, ncol), complex)
        D = np.empty((b - a, ncol))
        strips = "nodes" in st
        nstart, nnode = (st["nstart"], st["nnode"]) if strips else (np.zeros(1, np.int64), np.zeros(1, np.int64))
        m = st["nodes"] if strips else 0
        Ls, Gs, Ds = np.empty((b - a, m)), np.empty((b - a, m), complex), np.empty((b - a, m))
        if ncol:
            Z = st["Z"] if not st["wavy"] else st["Z"][a:b]
            _po_kernel(st["ref"][a:b], st["R"][a:b], st["vref"][a:b], st["w"][a:b], self.cB, self.nB, self.off,
                       self.area, self.src, col_f, col_k, st["cast_id"][a:b], st["vis"], self.radar.wavelength,
                       self.horizontal, complex(self.sea.permittivity), self.fresnel_hull, self.eps_hull, L, G, D,
                       st["wavy"], Z, st["gidx"], st["gw"], strips, nstart, nnode, self.strip_w, Ls, Gs, Ds)
        self.stats["kernel_s"] += time.perf_counter() - t0
        if strips:  # the node columns replace the facet columns, in the same (kind-major) order
            L, G, D = Ls, Gs, Ds
            col_f, col_k = np.repeat(col_f, nnode), np.repeat(col_k, nnode)
            ncol = col_f.size
        self.stats["lit"] = self.stats.get("lit", 0) + int(np.count_nonzero(G))  # lit (facet, kind) cells
        legs = np.array(KIND_LEGS, int)[col_k]  # [ncol, 2]: each column's incident and scattered source
        return PathTable(st["t"][a:b], L, G, D, np.full(ncol, -1), col_k,
                         info={"casts": st["ncast"], "facets": self.num_facets},
                         source_in=self.src[legs[:, 0]][None], source_out=self.src[legs[:, 1]][None], facet=col_f,
                         scatterer_doppler=st["sdop"][a:b])
