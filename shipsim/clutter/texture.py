"""Compound-K amplitude statistics: gamma texture x complex Gaussian speckle (Ward 1981; Ward, Tough & Watts,
*Sea Clutter: Scattering, the K Distribution and Radar Performance*, IET 2006, ch. 2 and 8).

The clutter of a cell is z = sqrt(tau) s with speckle s complex Gaussian (E|s|^2 = 1) and texture tau gamma
distributed with shape nu and mean 1, p(tau) = nu^nu tau^(nu-1) exp(-nu tau) / Gamma(nu). The amplitude |z| is
K-distributed and the intensity I = |z|^2 has <I^2> / <I>^2 = 2 (1 + 1/nu).

* Shape nu: the empirical model of Ward, Tough & Watts (2006, eq. 8.? after Watts & Wicks 1990),
  log10 nu = (2/3) log10(psi_deg) + (5/8) log10(A_c) - k_pol - cos(2 theta_sw) / 3, with A_c the cell area
  [m^2], k_pol = 1.39 (VV) or 2.09 (HH), theta_sw the look direction relative to the swell; clipped to
  [0.1, 50] (the fitted data: grazing 0.1-10 deg, I and X band).
* Correlation: tau is a Gaussian process g mapped through the gamma quantile, tau = F_nu^-1(Phi(g)) (a
  Gaussian copula, exact gamma marginals for any nu). g is separable AR(1): exp(-|dt| / T_g) in time and
  exp(-|dx| / L_g) in range, with T_g and L_g chosen so that the *texture's own* correlation coefficient falls
  to 1/e at the stated decorrelation time and length (:func:`copula_correlation` maps a Gaussian correlation
  to the texture's by the Hermite expansion of F_nu^-1(Phi(.)).
"""

from __future__ import annotations

import math

import numpy as np


def ward_shape(psi, area, polarization="V", swell_angle=math.pi / 4):
    """K shape nu [-] from the empirical model (module docstring): grazing ``psi`` [rad], cell ``area`` [m^2],
    ``swell_angle`` the look direction relative to the swell direction [rad]."""
    kpol = 1.39 if str(polarization).upper() == "V" else 2.09
    psid = np.degrees(np.asarray(psi, float))
    lg = (2 / 3) * np.log10(np.maximum(psid, 1e-6)) + (5 / 8) * np.log10(np.maximum(area, 1e-6)) - kpol \
        - math.cos(2 * swell_angle) / 3
    return np.clip(10.0**lg, 0.1, 50.0)


def gamma_quantile(nu, u):
    """F_nu^-1(u) of the unit-mean gamma distribution of shape ``nu`` (array-broadcast)."""
    from scipy.special import gammaincinv

    nu = np.asarray(nu, float)
    return gammaincinv(nu, u) / nu


def texture_from_gaussian(nu, g):
    """Texture tau = F_nu^-1(Phi(g)) [-] of a standard Gaussian ``g`` (same shape; ``nu`` broadcast)."""
    from scipy.special import ndtr

    u = np.clip(ndtr(g), 1e-15, 1 - 1e-15)
    return gamma_quantile(nu, u)


def _hermite_coefficients(nu, kmax=40, n=8001):
    """c_k^2 / k! of f(x) = F_nu^-1(Phi(x)) in the probabilists' Hermite basis, k = 1..kmax, and var f."""
    x = np.linspace(-9, 9, n)
    w = np.exp(-x * x / 2) / math.sqrt(2 * math.pi)
    f = texture_from_gaussian(nu, x)
    he_prev, he = np.ones_like(x), x.copy()
    out = []
    fact = 1.0
    for k in range(1, kmax + 1):
        fact *= k
        ck = np.trapezoid(f * he * w, x)
        out.append(ck * ck / fact)
        he_prev, he = he, x * he - k * he_prev
    var = np.trapezoid((f - np.trapezoid(f * w, x)) ** 2 * w, x)
    return np.asarray(out), var


def copula_correlation(nu, rho):
    """Correlation coefficient of tau = F_nu^-1(Phi(g)) for Gaussian g of correlation ``rho`` (array)."""
    a, var = _hermite_coefficients(float(nu))
    rho = np.asarray(rho, float)
    k = np.arange(1, a.size + 1)
    return np.sum(a[None, :] * rho.reshape(-1, 1) ** k[None, :], axis=1).reshape(rho.shape) / var


def gaussian_correlation_for(nu, target=math.exp(-1)):
    """The Gaussian correlation rho_g whose texture correlation is ``target`` (bisection on
    :func:`copula_correlation`)."""
    a, var = _hermite_coefficients(float(nu))
    k = np.arange(1, a.size + 1)
    lo, hi = 0.0, 1.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if np.sum(a * mid**k) / var < target:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def gaussian_scale(nu, scale):
    """Scale (time or length) of the Gaussian AR(1) whose texture correlation falls to 1/e at ``scale``:
    rho_g(scale) = exp(-scale / scale_g), so scale_g = scale / (-ln rho_g)."""
    rg = gaussian_correlation_for(nu)
    return scale / (-math.log(rg))


def patch_shape(nu, weights, spacing, length, tol=1e-9, max_iter=20):
    """(nu_patch [-], b [-]): the shape of patch textures whose weighted average over a compressed cell has the
    shape ``nu``, and the range AR(1) coefficient of their Gaussian process. The cell's texture is
    tau_c = sum_q w_q tau_q / sum_q w_q (``weights`` w_q = |T(q)|^2 [M] of the compressed response at the patch
    spacing ``spacing`` [m]), the patch textures gamma of shape nu_p and unit mean, correlated by the copula of a
    Gaussian AR(1) b^|d| whose texture correlation falls to 1/e at ``length`` [m]; its variance is
    var tau_c = (1 / nu_p) sum_{d} W(d) rho_nu_p(b^|d|), W the autocorrelation of w / sum w and rho the copula
    correlation (:func:`copula_correlation`). Solved for var tau_c = 1 / nu by the fixed point
    nu_p = nu S(nu_p), S = sum_d W(d) rho (a contraction: S varies slowly with nu_p; 3-4 steps to 1e-9)."""
    w = np.asarray(weights, float)
    w = w / w.sum()
    W = np.correlate(w, w, mode="full")
    d = np.abs(np.arange(-(w.size - 1), w.size))
    nup = float(nu)
    b = 0.0
    for _ in range(max_iter):
        a, var = _hermite_coefficients(nup)
        k = np.arange(1, a.size + 1)
        lo, hi = 0.0, 1.0  # rho_g whose texture correlation is 1/e (as gaussian_correlation_for)
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if np.sum(a * mid**k) / var < math.exp(-1):
                lo = mid
            else:
                hi = mid
        rg = 0.5 * (lo + hi)
        b = rg ** (spacing / length)  # exp(-spacing / length_g), length_g = length / (-ln rho_g)
        rho = np.sum(a[None, :] * (b ** d)[:, None] ** k[None, :], axis=1) / var
        new = float(nu) * float(np.sum(W * rho))
        done = abs(new - nup) <= tol * nup
        nup = new
        if done:
            break
    return nup, b
