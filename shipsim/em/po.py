"""Physical optics (PO) of flat triangular facets: the exact triangle integral, the bistatic PO scattering
amplitude of a perfectly conducting (or Fresnel-reflecting) facet, and the facet subdivision rule. Pure numpy and
numba; no ray tracer (shadowing is the backend's job, :mod:`shipsim.backends.po`).

Conventions (docs/conventions.md): phasors exp(+j omega t), a wave travelling along the unit vector k^ is
exp(-j k k^ . r), k = 2 pi / lambda.

**Scattering amplitude.** A plane wave of unit amplitude and polarisation e_i, travelling along k_i (from the
source to the facet), falls on a flat PEC facet of outward unit normal n. The PO surface current
J = 2 n x H_i radiates towards the unit direction s (from the facet to the receiver) the far field

    E_s = E_0 e^{-jkR} / (sqrt(4 pi) R) * S,     S = j (sqrt(4 pi) / lambda) p I(q),

with the **vector polarisation factor** p = e_r . [k_i (n . e_i) - e_i (n . k_i)] (e_r the receive polarisation)
and the **triangle integral** I(q) = \\int_T exp(j q . (r - c)) dS over the facet, phase-referenced to its
centroid c, q = k (s - k_i). So |S|^2 is the bistatic RCS sigma [m^2] (4 pi R^2 |E_s|^2 / |E_0|^2). A broadside
plate of area A gives S = j sqrt(4 pi) A / lambda: sigma = 4 pi A^2 / lambda^2. The factor j is PO's (a flat
plate's specular return leads a point scatterer of the same RCS by 90 deg); relative phases between facets, which
are what the echo depends on, are exact. The facet is lit and seen only when n . k_i < 0 and n . s > 0 (both
legs on its outer side); occlusion by other facets is tested by the backend's ray casts.

**Polarisation basis.** For a propagation direction k: e_H(k) = z^ x k / |z^ x k|, e_V(k) = e_H(k) x k. The
transmitted wave of a leg from source T has e_i = e_pol(k_i); the receive polarisation of a leg towards T is
e_r = e_pol(-s), the transmit basis of the reversed direction, so a monostatic co-polar return has p = |n . k_i|.
For a leg through the sea (virtual source: the radar's image) this basis is the one in which shipsim's Fresnel
coefficients are defined (:func:`shipsim.sea.water.fresnel_reflection`: Gamma_H a ratio of E fields, Gamma_V of
H fields along e_H), so the sea-bounce field is Gamma times the image source's wave.

**Path gain.** As every backend (:class:`shipsim.paths.PathTable`): the square root of received over
transmitted power for isotropic antennas, without the propagation phase exp(-j k L). With the radar equation
(:func:`shipsim.backends.free_space.path_gain`) gain = lambda S / ((4 pi)^1.5 r_in r_out)
= j p I / (4 pi r_in r_out), times the sea's Gamma per sea-bounce leg, at the path length L = r_in + r_out of
the centroid.

**Material.** ``pec`` (default), or ``fresnel``: the PEC amplitude times the facet's Fresnel reflection at the
local incidence angle of the incident leg, the incident polarisation split into its TE and TM parts with respect
to the facet's plane of incidence, each normalised by its PEC limit: f = c_TE^2 (-Gamma_H) + c_TM^2 Gamma_V
(c_TE = e_i . t, t the unit normal of the plane of incidence). Exact for monostatic incidence on a plane
half-space in either pure polarisation; the cross-polar part and bistatic corrections are not modelled.

**Triangle integral** (Gordon 1975, in its divided-difference form). With the vertex phases phi_m = q . (v_m - c),
m = 0, 1, 2, and the facet area A,

    I = -2 A exp(jx)[phi_0, phi_1, phi_2],

the second divided difference of exp(jx) (Hermite-Genocchi: \\int_simplex f'' = f[x0, x1, x2], f'' = -exp(jx)).
It is evaluated with the two most distant phases in the denominator, f[x0,x1,x2] = (f[c,b] - f[c,a]) / (b - a),
f[c,x] = j e^{jc} E1(j(x - c)), E1(jd) = sin d / d + j 2 sin^2(d/2) / d (no cancellation for small d); when
all three phases lie within 1e-2 rad of each other (a facet nearly normal to q, or q -> 0), by the series about
their mean m, f[x0,x1,x2] = e^{jm} sum_n j^{n+2} h_n(x - m) / (n + 2)!, n <= 5 (h_n the complete homogeneous
symmetric polynomials). Relative error below 1e-12 everywhere (tested against quadrature), I(0) = A exactly.

**Subdivision rule** (:func:`subdivide`). The phase of a facet is exact at any size (the integral is exact for
the plane wave), but each facet is one path with one delay (its centroid's): its echo is placed at one range, so
facets must be small against the range resolution c / (2B). shipsim splits every triangle at the midpoint of its
longest edge until every edge is at most ``max_edge`` (default c / (4B): half the range resolution, 0.75 m for
the paper's 100 MHz), so a facet's range extent is below half a resolution cell. The plane-wave (Fraunhofer)
assumption within a facet needs k D^2 / R <= pi / 8 at range R (two legs, D the longest edge), i.e.
D <= sqrt(lambda R / 16) (5.6 m at 3 GHz and 5 km): the backend warns when the facets are larger.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

#: phases within this spread [rad] use the series of the divided difference
SERIES_SPREAD = 1e-2
_FACT = [math.factorial(n) for n in range(10)]


# -- the triangle integral ------------------------------------------------------------------------------------
@nb.njit(cache=True, inline="always")
def _sinc(x):
    """sin(x) / x, with its series near 0."""
    if abs(x) < 1e-4:
        return 1.0 - x * x / 6.0
    return math.sin(x) / x


@nb.njit(cache=True, inline="always")
def _dd1(c, x):
    """First divided difference of exp(jx) at (c, x): j e^{jc} E1(j(x - c)), stable for x -> c."""
    d = x - c
    e1 = complex(_sinc(d), 0.5 * d * _sinc(0.5 * d) ** 2)
    return 1j * complex(math.cos(c), math.sin(c)) * e1


@nb.njit(cache=True)
def dd2(x0, x1, x2):
    """Second divided difference of exp(jx) at the real points x0, x1, x2 (any of them equal)."""
    d01, d02, d12 = abs(x0 - x1), abs(x0 - x2), abs(x1 - x2)
    if max(d01, max(d02, d12)) < SERIES_SPREAD:
        m = (x0 + x1 + x2) / 3.0
        a, b, c = x0 - m, x1 - m, x2 - m
        # complete homogeneous symmetric polynomials h_n(a, b, c), n = 0..5, by h_n(a..c) = h_n(a..b) + c h_{n-1}
        ha = np.empty(6)
        hb = np.empty(6)
        hc = np.empty(6)
        for n in range(6):
            ha[n] = a**n
        hb[0] = 1.0
        for n in range(1, 6):
            hb[n] = ha[n] + b * hb[n - 1]
        hc[0] = 1.0
        for n in range(1, 6):
            hc[n] = hb[n] + c * hc[n - 1]
        s = 0j
        jp = -1.0 + 0j  # j^(n+2), n = 0
        fact = 2.0
        for n in range(6):
            s += jp * hc[n] / fact
            jp *= 1j
            fact *= n + 3
        return complex(math.cos(m), math.sin(m)) * s
    # the two most distant phases in the denominator
    if d01 >= d02 and d01 >= d12:
        a, b, c = x0, x1, x2
    elif d02 >= d12:
        a, b, c = x0, x2, x1
    else:
        a, b, c = x1, x2, x0
    return (_dd1(c, b) - _dd1(c, a)) / (b - a)


@nb.njit(cache=True, inline="always")
def tri_integral(p0, p1, p2, area):
    """\\int_T exp(j q.(r - c)) dS from the vertex phases p_m = q.(v_m - c) [rad] and the area [m^2]."""
    return -2.0 * area * dd2(p0, p1, p2)


@nb.njit(cache=True)
def _tri_integral_many(ph, area, out):
    for i in range(ph.shape[0]):
        out[i] = tri_integral(ph[i, 0], ph[i, 1], ph[i, 2], area[i])
    return out


def triangle_integral(q, vertices):
    """Exact \\int_T exp(j q . (r - c)) dS over triangles, phase-referenced to their centroids c [m^2].

    ``q`` [..., 3] [rad/m]; ``vertices`` [..., 3 (vertex), 3 (xyz)] [m]; broadcast together. Returns complex
    [...]."""
    q = np.asarray(q, float)
    v = np.asarray(vertices, float)
    shape = np.broadcast_shapes(q.shape[:-1], v.shape[:-2])
    q = np.broadcast_to(q, shape + (3,)).reshape(-1, 3)
    v = np.broadcast_to(v, shape + (3, 3)).reshape(-1, 3, 3)
    c = v.mean(axis=1)
    ph = np.einsum("ni,nmi->nm", q, v - c[:, None, :])
    area = 0.5 * np.linalg.norm(np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]), axis=1)
    out = np.empty(ph.shape[0], complex)
    _tri_integral_many(np.ascontiguousarray(ph), area, out)
    return out.reshape(shape)


# -- facets ---------------------------------------------------------------------------------------------------
def facets(vertices, faces):
    """(centroids [F, 3], unit normals [F, 3], areas [F], vertex offsets from the centroid [F, 3, 3]) of a
    triangle mesh (normals by the right-hand rule of the face's vertex order)."""
    v = np.asarray(vertices, float)[np.asarray(faces)]
    c = v.mean(axis=1)
    cr = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    nrm = np.linalg.norm(cr, axis=1)
    return c, cr / np.where(nrm > 0, nrm, 1.0)[:, None], 0.5 * nrm, v - c[:, None, :]


def subdivide(vertices, faces, max_edge):
    """Split triangles at the midpoint of their longest edge until no edge is longer than ``max_edge`` [m].

    Returns (triangles [F', 3, 3] [m], parent face index [F']). The pieces tile each parent exactly (same plane,
    same normal, areas sum to the parent's); the mesh need not stay conforming (PO integrates each facet on its
    own)."""
    if not max_edge > 0:
        raise ValueError(f"max_edge: must be > 0, got {max_edge!r}")
    tri = np.asarray(vertices, float)[np.asarray(faces)]
    parent = np.arange(len(tri))
    done_t, done_p = [], []
    while len(tri):
        e = np.stack([np.linalg.norm(tri[:, 1] - tri[:, 0], axis=1), np.linalg.norm(tri[:, 2] - tri[:, 1], axis=1),
                      np.linalg.norm(tri[:, 0] - tri[:, 2], axis=1)], axis=1)
        big = e.max(axis=1) > max_edge
        done_t.append(tri[~big])
        done_p.append(parent[~big])
        tri, parent, e = tri[big], parent[big], e[big]
        k = np.argmax(e, axis=1)  # longest edge k runs from vertex k to vertex k+1
        i0 = np.arange(len(tri))
        a = tri[i0, k]
        b = tri[i0, (k + 1) % 3]
        o = tri[i0, (k + 2) % 3]
        mid = 0.5 * (a + b)
        t1 = np.stack([a, mid, o], axis=1)  # same orientation as (a, b, o)
        t2 = np.stack([mid, b, o], axis=1)
        tri = np.concatenate([t1, t2])
        parent = np.concatenate([parent, parent])
    t = np.concatenate(done_t) if done_t else np.zeros((0, 3, 3))
    p = np.concatenate(done_p) if done_p else np.zeros(0, int)
    order = np.argsort(p, kind="stable")
    return t[order], p[order]


def subdivided_count(vertices, faces, max_edge, limit):
    """How many facets :func:`subdivide` makes of the mesh with ``max_edge`` [m] (the same longest-edge bisection,
    counting only), or ``limit + 1`` as soon as it would exceed ``limit``: the work is bounded by ``limit``
    triangles, whatever the mesh and ``max_edge``."""
    if not max_edge > 0:
        raise ValueError(f"max_edge: must be > 0, got {max_edge!r}")
    tri = np.asarray(vertices, float)[np.asarray(faces)]
    count = 0
    while len(tri):
        e = np.stack([np.linalg.norm(tri[:, 1] - tri[:, 0], axis=1), np.linalg.norm(tri[:, 2] - tri[:, 1], axis=1),
                      np.linalg.norm(tri[:, 0] - tri[:, 2], axis=1)], axis=1)
        big = e.max(axis=1) > max_edge
        count += int(np.count_nonzero(~big))
        if count + 2 * int(np.count_nonzero(big)) * bool(big.any()) > limit:  # each big one gives >= 2
            return limit + 1
        tri, e = tri[big], e[big]
        k = np.argmax(e, axis=1)
        i0 = np.arange(len(tri))
        a, b, o = tri[i0, k], tri[i0, (k + 1) % 3], tri[i0, (k + 2) % 3]
        mid = 0.5 * (a + b)
        tri = np.concatenate([np.stack([a, mid, o], axis=1), np.stack([mid, b, o], axis=1)])
    return count


def default_max_edge(bandwidth):
    """The subdivision rule's default longest facet edge [m]: half the range resolution, c / (4 B)."""
    from ..constants import C0

    return C0 / (4.0 * float(bandwidth))


def fraunhofer_max_edge(wavelength, range_m):
    """Longest facet edge [m] for the plane-wave assumption at ``range_m``: k D^2 / R <= pi / 8."""
    return math.sqrt(wavelength * range_m / 16.0)


# -- polarisation and the scattering amplitude ----------------------------------------------------------------
def pol_basis(k, polarization):
    """Unit polarisation vector e_pol(k) [..., 3] of waves travelling along the unit vectors ``k`` [..., 3]
    (module docstring); a vertical k uses x^ as its horizontal reference."""
    k = np.asarray(k, float)
    h = np.stack([-k[..., 1], k[..., 0], np.zeros(k.shape[:-1])], axis=-1)  # z x k
    nh = np.linalg.norm(h, axis=-1, keepdims=True)
    h = np.where(nh > 1e-12, h / np.where(nh > 0, nh, 1.0), np.array([1.0, 0.0, 0.0]))
    if str(polarization).upper() == "H":
        return h
    return np.cross(h, k)


def pec_fresnel_factor(eps, k_i, n, e_i):
    """Material factor of the ``fresnel`` hull (module docstring) [...] complex: relative permittivity ``eps``
    (Im <= 0), incident direction ``k_i``, facet normal ``n``, incident polarisation ``e_i``, all [..., 3]."""
    from ..sea.water import fresnel_reflection

    cos_t = np.clip(np.abs(np.einsum("...i,...i->...", n, k_i)), 0.0, 1.0)
    psi = np.arcsin(cos_t)  # grazing angle to the facet plane
    t = np.cross(k_i, n)
    nt = np.linalg.norm(t, axis=-1, keepdims=True)
    t = np.where(nt > 1e-12, t / np.where(nt > 0, nt, 1.0), pol_basis(k_i, "H"))
    c_te2 = np.einsum("...i,...i->...", e_i, t) ** 2
    return c_te2 * -fresnel_reflection(eps, psi, "H") + (1.0 - c_te2) * fresnel_reflection(eps, psi, "V")


def scattering_amplitude(k_i, s, normals, offsets, areas, wavelength, polarization="V", material="pec",
                         eps=None, lit=True):
    """Bistatic PO scattering amplitude S [...] (complex, |S|^2 = sigma [m^2]) of flat facets, phase-referenced
    to their centroids (module docstring).

    ``k_i`` unit propagation direction of the incident wave (source -> facet) and ``s`` unit direction towards
    the receiver (facet -> receiver), [..., 3]; ``normals`` [..., 3]; ``offsets`` vertex offsets from the
    centroid [..., 3, 3] [m]; ``areas`` [...] [m^2]; ``wavelength`` [m]; ``polarization`` 'V' or 'H';
    ``material`` 'pec' or 'fresnel' (with ``eps``); ``lit``: zero where the facet does not face both legs."""
    k_i, s, n = (np.asarray(a, float) for a in (k_i, s, normals))
    k = 2 * math.pi / wavelength
    q = k * (s - k_i)
    off = np.asarray(offsets, float)
    ph = np.einsum("...i,...mi->...m", q, off)
    shape = ph.shape[:-1]
    A = np.broadcast_to(np.asarray(areas, float), shape)
    I = np.empty(int(np.prod(shape, dtype=int)), complex)
    _tri_integral_many(np.ascontiguousarray(ph.reshape(-1, 3)), np.ascontiguousarray(A.reshape(-1)), I)
    I = I.reshape(shape)
    e_i = pol_basis(k_i, polarization)
    e_r = pol_basis(-s, polarization)
    nk = np.einsum("...i,...i->...", n, k_i)
    V = k_i * np.einsum("...i,...i->...", n, e_i)[..., None] - e_i * nk[..., None]
    p = np.einsum("...i,...i->...", e_r, V)
    S = 1j * math.sqrt(4 * math.pi) / wavelength * p * I
    if material == "fresnel":
        S = S * pec_fresnel_factor(eps, k_i, n, e_i)
    elif material != "pec":
        raise ValueError(f"material: must be 'pec' or 'fresnel', got {material!r}")
    if lit:
        S = np.where((nk < 0) & (np.einsum("...i,...i->...", n, s) > 0), S, 0.0)
    return S


def mesh_rcs(vertices, faces, k_i, s, wavelength, polarization="V", max_edge=None, lit=True):
    """Far-field bistatic PO RCS [m^2] of a whole mesh without occlusion between facets (a convex body, or one
    plate): sigma = |sum_f S_f exp(j q . c_f)|^2 with q = k (s - k_i). ``k_i``, ``s`` unit vectors [3] or
    [M, 3] (one RCS per row)."""
    if max_edge is not None:
        tri, _ = subdivide(vertices, faces, max_edge)
        v = tri.reshape(-1, 3)
        f = np.arange(len(v)).reshape(-1, 3)
    else:
        v, f = vertices, faces
    c, n, a, off = facets(v, f)
    k_i = np.atleast_2d(np.asarray(k_i, float))
    s = np.atleast_2d(np.asarray(s, float))
    out = np.empty(max(len(k_i), len(s)))
    k = 2 * math.pi / wavelength
    for m in range(out.size):
        ki, sm = k_i[min(m, len(k_i) - 1)], s[min(m, len(s) - 1)]
        S = scattering_amplitude(ki[None], sm[None], n, off, a, wavelength, polarization, lit=lit)
        out[m] = abs(np.sum(S * np.exp(1j * (c @ (k * (sm - ki)))))) ** 2
    return out
