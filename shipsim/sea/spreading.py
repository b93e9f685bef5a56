"""Directional spreading functions D(theta) [1/rad] about a mean direction, normalised over (-pi, pi]."""

from __future__ import annotations

import math

import numpy as np

from ..errors import check_count, check_positive, short_repr

SPREADING_KINDS = ("none", "cos2s", "cos2")


def wrap_angle(a):
    """Wrap angles [rad] to (-pi, pi]."""
    a = np.asarray(a, dtype=float)
    w = np.mod(a + np.pi, 2 * np.pi) - np.pi
    return np.where(w == -np.pi, np.pi, w)


def spreading_function(theta, theta0=0.0, kind="cos2s", s=10.0):
    """Directional spreading D(theta) [1/rad], with int_{-pi}^{pi} D dtheta = 1 for any theta0.

    kind 'cos2s': D = C(s) cos^{2s}((theta - theta0)/2), C(s) = 2^(2s-1) Gamma(s+1)^2 / (pi Gamma(2s+1))
    (Longuet-Higgins et al. 1963; computed through log-gamma so large s does not overflow).
    kind 'cos2':  D = (2/pi) cos^2(theta - theta0) for |theta - theta0| < pi/2, else 0 (ITTC).
    The difference theta - theta0 is wrapped to (-pi, pi], so the 0/360 deg wrap is seamless.
    ``theta``, ``theta0`` [rad]; ``s`` spreading exponent (> 0).
    """
    d = wrap_angle(np.asarray(theta, dtype=float) - theta0)
    if kind == "cos2s":
        from scipy import special  # here, not at import: scipy.special costs ~0.15 s of every run

        s = check_positive("s", s)
        logc = (2 * s - 1) * math.log(2.0) + 2 * special.gammaln(s + 1) - math.log(math.pi) - special.gammaln(2 * s + 1)
        return np.exp(logc) * np.abs(np.cos(d / 2)) ** (2 * s)
    if kind == "cos2":
        return np.where(np.abs(d) < np.pi / 2, (2 / np.pi) * np.cos(d) ** 2, 0.0)
    raise ValueError(f"kind: unknown spreading kind {short_repr(kind)}, expected one of {list(SPREADING_KINDS)}")


def direction_bins(theta0, kind, s=10.0, n=15):
    """Discretise a spreading function into ``n`` equal-width direction bins.

    Returns (theta [rad] shape [n], weight shape [n]) with sum(weight) == 1 exactly, weight the integral of D over
    each bin (by 20-point Gauss-Legendre in the bin). For kind 'none' returns ([theta0], [1.0]).
    """
    if kind == "none":
        return np.array([float(theta0)]), np.array([1.0])
    check_count("n", n)
    half = np.pi if kind == "cos2s" else np.pi / 2
    edges = np.linspace(-half, half, int(n) + 1)
    x, wq = np.polynomial.legendre.leggauss(20)
    mids = 0.5 * (edges[1:] + edges[:-1])
    hw = 0.5 * (edges[1:] - edges[:-1])
    pts = mids[:, None] + hw[:, None] * x[None, :]
    wts = (spreading_function(pts + theta0, theta0, kind, s) * wq[None, :]).sum(1) * hw
    wts = wts / wts.sum()
    return wrap_angle(mids + theta0), wts


def direction_quadrature(theta0, kind, s=10.0, n=15, q=5):
    """Direction bins with a quadrature inside each: what an exact bin integral of f(theta) D(theta) needs.

    Returns (theta [rad] shape [n], nodes [rad] shape [n, q], weights shape [n, q]): the bin centres of
    :func:`direction_bins`, ``q`` Gauss-Legendre nodes in each bin and their weights D(node) w_q h (h the bin's half
    width), scaled so that ``weights.sum(1)`` equals :func:`direction_bins`' bin weights (sum 1). Then
    ``sum_q f(nodes[m, q]) weights[m, q]`` integrates f D over bin m (exact for f D a polynomial of degree 2q-1 in
    the bin). For kind 'none' returns ([theta0], [[theta0]], [[1.0]]).
    """
    if kind == "none":
        return np.array([float(theta0)]), np.array([[float(theta0)]]), np.array([[1.0]])
    centres, bin_w = direction_bins(theta0, kind, s, n)
    half = np.pi if kind == "cos2s" else np.pi / 2
    nn = int(n)
    edges = np.linspace(-half, half, nn + 1)
    x, wq = np.polynomial.legendre.leggauss(int(q))
    mids = 0.5 * (edges[1:] + edges[:-1])
    hw = 0.5 * (edges[1:] - edges[:-1])
    rel = mids[:, None] + hw[:, None] * x[None, :]
    w = spreading_function(rel + theta0, theta0, kind, s) * wq[None, :] * hw[:, None]
    tot = w.sum(1, keepdims=True)
    w = np.where(tot > 0, w / np.where(tot > 0, tot, 1.0) * bin_w[:, None], 0.0)
    return centres, wrap_angle(rel + theta0), w
