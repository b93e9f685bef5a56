"""Sea-water permittivity and the Fresnel reflection of a flat sea.

* :func:`seawater_permittivity`  -- complex relative permittivity eps = eps' - j eps'' of sea (or pure) water,
  Recommendation ITU-R P.527-6 (09/2021) section 5.1: a double-Debye relaxation plus the ionic conduction term
* :func:`seawater_conductivity`  -- ionic (static) conductivity sigma(T, S) [S/m] (Stogryn et al. / Meissner-Wentz)
* :func:`effective_conductivity` -- sigma_eff = eps'' omega eps0 [S/m], the (eps', sigma) pair of a ray tracer
* :func:`fresnel_reflection`     -- reflection coefficient of a flat air/medium interface, V or H polarisation
* :func:`sea_permittivity`       -- the sea of a run at one frequency: explicit (eps', sigma) or ITU-R P.527 water

Phasors use exp(+j omega t) (docs/conventions.md), so a lossy medium has Im(eps) < 0:

    eps(f) = (eps_s - eps_1) / (1 + j f/f1) + (eps_1 - eps_inf) / (1 + j f/f2) + eps_inf - j sigma / (2 pi f eps0)

Two parameter sets are available (``model``):

``"itu-r-p527-6"`` (default)
    P.527-6 eqs (5)-(27). Pure water (eqs 8-13) is the Liebe, Hufford & Manabe (1991) double Debye in
    theta = 300 / (T + 273.15) - 1; the salinity factors (eqs 17-21) are those of Meissner & Wentz (2004),
    with the 2012 update of eps_s and f1; sigma (eqs 22-27) is Meissner & Wentz (2004) eqs 11-16. **One
    correction:** the T^3 coefficient of the f1 salinity factor (eq. 18) is used as -3.5594e-7. P.527-6 prints (and
    MATLAB's ``earthSurfacePermittivity`` uses) +3.5594e-7, copied from a sign misprint in Meissner & Wentz
    (2012) Table VII that the authors' own code (RSS RTM) and RTTOV SURFEM-Ocean correct; with the printed
    sign f1 rises by 23 % at 20 degC, 35 psu instead of 3 %, and the polynomial no longer meets the linear
    form that RSS uses above 30 degC. P.527-6 also rounds 1/(2 pi eps0) to 18 GHz m/S; here eps0 is exact.
``"meissner-wentz-2004"``
    Meissner & Wentz (2004) eqs 6-17, Tables III and VI, for pure and saline water alike.

Validity: 0 < f <= 1000 GHz, -2 <= T <= 40 degC (the sea-water fits used data up to about 30 degC),
0 <= S <= 40 psu. From 1 to 10 GHz (0-30 degC, 0-40 psu) the two models agree within 2 % in eps' and eps''.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..constants import EPS0
from ..errors import short_repr

WATER_MODELS = ("itu-r-p527-6", "meissner-wentz-2004")

#: Validity limits of the water models
FREQUENCY_MAX_HZ = 1.0e12
TEMPERATURE_RANGE_C = (-2.0, 40.0)
SALINITY_RANGE_PSU = (0.0, 40.0)


@dataclass(frozen=True)
class DebyeParameters:
    """Double-Debye parameters of water at (T, S); arrays broadcast over the inputs.

    ``eps_s`` static, ``eps_1`` intermediate, ``eps_inf`` high-frequency relative permittivity [-];
    ``f1_hz``, ``f2_hz`` the two relaxation frequencies [Hz]; ``sigma_s_m`` ionic conductivity [S/m].
    """

    eps_s: np.ndarray
    eps_1: np.ndarray
    eps_inf: np.ndarray
    f1_hz: np.ndarray
    f2_hz: np.ndarray
    sigma_s_m: np.ndarray


def _checked(name, value, lo, hi, lo_open=False, unit=""):
    """Float array of ``value``; ValueError naming ``name`` and the first bad value unless all lie in range."""
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: must be a number, got {short_repr(value)}") from None
    bad = ~np.isfinite(a) | (a > hi) | ((a <= lo) if lo_open else (a < lo))
    if np.any(bad):
        v = float(a[bad].flat[0])
        interval = f"{'(' if lo_open else '['}{lo:g}, {hi:g}]{unit}"
        raise ValueError(f"{name}: must be in {interval}, got {v!r}")
    return a


def _check_model(model):
    if model not in WATER_MODELS:
        raise ValueError(f"model: must be one of {list(WATER_MODELS)}, got {short_repr(model)}")


def seawater_conductivity(temperature_c, salinity_psu):
    """Ionic conductivity of sea water sigma(T, S) [S/m] (P.527-6 eqs 22-27 = Meissner & Wentz 2004 eqs 11-16).

    sigma = sigma35(T) R15(S) R_T(T, S) / R15(S), the Stogryn et al. (1995) form:

    * sigma35 = 2.903602 + 8.607e-2 T + 4.738817e-4 T^2 - 2.991e-6 T^3 + 4.3047e-9 T^4 (sea water of 35 psu)
    * R15 = S (37.5109 + 5.45216 S + 1.4409e-2 S^2) / (1004.75 + 182.283 S + S^2) (ratio to 35 psu at 15 degC)
    * R_T / R15 = 1 + alpha0 (T - 15) / (alpha1 + T), alpha0 = (6.9431 + 3.2841 S - 9.9486e-2 S^2) /
      (84.850 + 69.024 S + S^2), alpha1 = 49.843 - 0.2276 S + 0.198e-2 S^2

    ``temperature_c`` T [degC] in [-2, 40], ``salinity_psu`` S [psu] in [0, 40], broadcast together.
    Zero for pure water (S = 0); 4.2914 S/m at 15 degC, 35 psu (the PSS-78 reference conductivity).
    """
    t = _checked("temperature_c", temperature_c, *TEMPERATURE_RANGE_C, unit=" degC")
    s = _checked("salinity_psu", salinity_psu, *SALINITY_RANGE_PSU, unit=" psu")
    sigma35 = 2.903602 + t * (8.607e-2 + t * (4.738817e-4 + t * (-2.991e-6 + t * 4.3047e-9)))
    r15 = s * (37.5109 + s * (5.45216 + s * 1.4409e-2)) / (1004.75 + s * (182.283 + s))
    alpha0 = (6.9431 + s * (3.2841 - s * 9.9486e-2)) / (84.850 + s * (69.024 + s))
    alpha1 = 49.843 + s * (-0.2276 + s * 0.198e-2)
    return sigma35 * r15 * (1.0 + alpha0 * (t - 15.0) / (alpha1 + t))


def debye_parameters(temperature_c=20.0, salinity_psu=35.0, model="itu-r-p527-6"):
    """Double-Debye parameters of water (see the module docstring for the two ``model`` choices).

    ``temperature_c`` T [degC] in [-2, 40], ``salinity_psu`` S [psu] in [0, 40], broadcast together.
    Returns :class:`DebyeParameters` (relaxation frequencies in Hz).
    """
    _check_model(model)
    sigma = seawater_conductivity(temperature_c, salinity_psu)
    t = np.asarray(temperature_c, dtype=float)
    s = np.asarray(salinity_psu, dtype=float)
    if model == "itu-r-p527-6":
        # pure water, P.527-6 eqs 8-13 (Liebe et al. 1991); f1, f2 in GHz
        theta = 300.0 / (t + 273.15) - 1.0
        eps_s = 77.66 + 103.3 * theta
        eps_1 = 0.0671 * eps_s
        eps_inf = 3.52 - 7.52 * theta
        f1 = 20.20 - 146.4 * theta + 316.0 * theta**2
        f2 = 39.8 * f1
        # salinity, eqs 17-21; the T^3 term of eq. 18 with the corrected sign (module docstring)
        eps_s = eps_s * np.exp(s * (-3.33330e-3 + 4.74868e-6 * s))
        f1 = f1 * (1.0 + s * (2.3232e-3 + t * (-7.9208e-5 + t * (3.6764e-6 + t * (-3.5594e-7 + t * 8.9795e-9)))))
    else:
        # pure water, Meissner & Wentz (2004) eqs 7-8 and Table III; f1, f2 in GHz
        eps_s = (3.70886e4 - 8.2168e1 * t) / (4.21854e2 + t)
        eps_1 = 5.7230 + t * (2.2379e-2 - 7.1237e-4 * t)
        f1 = (45.0 + t) / (5.0478 + t * (-7.0315e-2 + 6.0059e-4 * t))
        eps_inf = 3.6143 + 2.8841e-2 * t
        f2 = (45.0 + t) / (1.3652e-1 + t * (1.4825e-3 + 2.4166e-4 * t))
        # salinity, eq. 17 and Table VI (b0..b5)
        eps_s = eps_s * np.exp(s * (-3.56417e-3 + 4.74868e-6 * s + 1.15574e-5 * t))
        f1 = f1 * (1.0 + s * (2.39357e-3 + t * (-3.13530e-5 + 2.52477e-7 * t)))
    # salinity factors common to both (MW 2004 Table VI b6..b12 = P.527-6 eqs 19-21)
    eps_1 = eps_1 * np.exp(s * (-6.28908e-3 + 1.76032e-4 * s - 9.22144e-5 * t))
    f2 = f2 * (1.0 + s * (-1.99723e-2 + 1.81176e-4 * t))
    eps_inf = eps_inf * (1.0 + s * (-2.04265e-3 + 1.57883e-4 * t))
    return DebyeParameters(eps_s, eps_1, eps_inf, f1 * 1e9, f2 * 1e9, sigma)


def seawater_permittivity(frequency_hz, temperature_c=20.0, salinity_psu=35.0, model="itu-r-p527-6"):
    """Complex relative permittivity of sea water eps = eps' - j eps'' [-] (exp(+j omega t): Im(eps) <= 0).

    eps = (eps_s - eps_1) / (1 + j f/f1) + (eps_1 - eps_inf) / (1 + j f/f2) + eps_inf - j sigma / (2 pi f eps0),
    with the parameters of :func:`debye_parameters` and sigma of :func:`seawater_conductivity`.

    Parameters
    ----------
    frequency_hz : f [Hz], 0 < f <= 1e12
    temperature_c : T [degC], -2 .. 40
    salinity_psu : S [psu], 0 .. 40 (0 = pure water)
    model : "itu-r-p527-6" (default) or "meissner-wentz-2004"

    All three broadcast together. Returns complex, the broadcast shape (a numpy scalar for scalar inputs).
    At 3 GHz, 20 degC, 35 psu: 69.75 - j 39.87 (sigma_eff = 6.65 S/m).
    """
    f = _checked("frequency_hz", frequency_hz, 0.0, FREQUENCY_MAX_HZ, lo_open=True, unit=" Hz")
    p = debye_parameters(temperature_c, salinity_psu, model)
    eps = ((p.eps_s - p.eps_1) / (1.0 + 1j * f / p.f1_hz) + (p.eps_1 - p.eps_inf) / (1.0 + 1j * f / p.f2_hz)
           + p.eps_inf - 1j * p.sigma_s_m / (2.0 * np.pi * f * EPS0))
    return eps[()]


def effective_conductivity(frequency_hz, temperature_c=20.0, salinity_psu=35.0, model="itu-r-p527-6"):
    """Effective conductivity sigma_eff = -Im(eps) omega eps0 [S/m] (dipolar loss plus ionic conduction).

    The (eps', sigma_eff) pair reproduces eps exactly in a solver that builds eps = eps' - j sigma / (eps0 omega)
    (Sionna RT radio materials). Tends to :func:`seawater_conductivity` as f -> 0. Arguments as for
    :func:`seawater_permittivity`; returns float, the broadcast shape.
    """
    eps = np.asarray(seawater_permittivity(frequency_hz, temperature_c, salinity_psu, model))
    f = np.asarray(frequency_hz, dtype=float)
    return (-eps.imag * 2.0 * np.pi * f * EPS0)[()]


def sea_permittivity(frequency, permittivity=None, conductivity_s_m=None, temperature_c=20.0, salinity_psu=35.0):
    """Complex relative permittivity of the sea at ``frequency`` [Hz]: explicit ``permittivity`` (real part) and
    ``conductivity_s_m`` [S/m], or ITU-R P.527 sea water (:func:`seawater_permittivity`) from ``temperature_c``
    [degC] and ``salinity_psu`` [psu]. Returns a complex scalar."""
    if permittivity is not None:
        sig = conductivity_s_m or 0.0
        return complex(permittivity, -sig / (2 * math.pi * frequency * EPS0))
    return complex(seawater_permittivity(frequency, temperature_c, salinity_psu))


def fresnel_reflection(eps, grazing_rad, polarization):
    """Reflection coefficient of a flat interface from air onto a medium of relative permittivity ``eps``.

    With the grazing angle psi (0 = grazing, pi/2 = normal incidence) and q = sqrt(eps - cos^2 psi):

    * ``'V'`` (TM, E in the plane of incidence): Gamma_V = (eps sin psi - q) / (eps sin psi + q), the ratio of
      the reflected to the incident H field (both along the same normal to the plane of incidence)
    * ``'H'`` (TE, E perpendicular to it):       Gamma_H = (sin psi - q) / (sin psi + q), the ratio of the E fields

    q is the normal wavenumber of the transmitted wave over k0, taken on the branch Im q <= 0, which for a
    passive medium (Im eps <= 0, exp(+j omega t)) is the principal square root: the transmitted wave
    exp(j omega t - j k0 (x cos psi - q z)) then decays into the medium (z -> -inf) and carries power into it
    (Re q >= 0). On the branch cut (eps real, eps < cos^2 psi) q = -j |q|, the evanescent root.

    Signs: both coefficients tend to -1 as psi -> 0 (grazing: the direct and reflected waves cancel on the
    surface). At normal incidence Gamma_H = (1 - sqrt(eps)) / (1 + sqrt(eps)) and Gamma_V = -Gamma_H (the
    reflected V reference is mirrored). For real eps > 1, Gamma_V = 0 at the Brewster angle tan psi_B =
    1 / sqrt(eps) and changes sign there. |Gamma| <= 1 for any passive medium. eps = 1 gives 0.

    Parameters
    ----------
    eps : complex relative permittivity, Im(eps) <= 0, any shape
    grazing_rad : grazing angle psi [rad] in [0, pi/2], any shape broadcastable with ``eps``
    polarization : 'V' or 'H' (case-insensitive)

    Returns
    -------
    Gamma : complex ndarray, the broadcast shape (a numpy scalar for scalar inputs)
    """
    pol = polarization.upper() if isinstance(polarization, str) else polarization
    if pol not in ("V", "H"):
        raise ValueError(f"polarization: must be 'V' or 'H', got {short_repr(polarization)}")
    try:
        e = np.asarray(eps, dtype=complex)
    except (TypeError, ValueError):
        raise ValueError(f"eps: must be a complex number, got {short_repr(eps)}") from None
    if np.any(~np.isfinite(e)):
        raise ValueError(f"eps: must be finite, got {complex(e[~np.isfinite(e)].flat[0])!r}")
    if np.any(e.imag > 0):
        raise ValueError(f"eps: must have Im(eps) <= 0 (passive medium, exp(+j omega t)), "
                          f"got {complex(e[e.imag > 0].flat[0])!r}")
    psi = _checked("grazing_rad", grazing_rad, 0.0, math.pi / 2)
    sin_psi = np.sin(psi)
    q = np.sqrt((e - 1.0) + sin_psi**2)  # = sqrt(eps - cos^2 psi), without the cancellation at eps ~ 1, psi ~ 0
    q = np.where(q.imag > 0, -q, q)  # only the branch cut of a passive medium: +j|q| -> -j|q|
    a = e * sin_psi if pol == "V" else sin_psi + 0j
    num, den = a - q, a + q
    with np.errstate(invalid="ignore", divide="ignore"):
        gamma = np.where(den == 0, 0.0, num / np.where(den == 0, 1.0, den))  # den = 0 only for eps = 1 at psi = 0
    return gamma[()]
