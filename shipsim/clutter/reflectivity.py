"""Mean normalised sea reflectivity sigma0 [m^2/m^2] of three empirical models, with their validity ranges.

* **NRL** (default): Gregers-Hansen & Mital, "An Improved Empirical Model for Radar Sea Clutter Reflectivity",
  NRL/MR/5310--12-9346 (2012), eq. 7 with the coefficients of its Appendix B (the authors' ``NRL_SigmaSea``
  listing, HH and VV fitted over 0-60 deg grazing), fitted to Nathanson's tables; grazing 0.1-60 deg, 0.5-35 GHz,
  sea state 0-6. No wind-direction term. (The same model as MATLAB Radar Toolbox ``seareflectivity``.)
* **GIT**: Horst, Dyer & Tuley, "Radar sea clutter model", Int. IEEE AP/S URSI Symposium (1978), as given by
  Ward, Tough & Watts, *Sea Clutter* (IET 2006) ch. 8 and Long, *Radar Reflectivity of Land and Sea* (2001);
  grazing 0.1-10 deg, 1-100 GHz (two frequency branches, below and above 12 GHz), average wave height > 0.
* **Hybrid**: Reilly & Dockery, "Influence of evaporation ducts on radar sea return", IEE Proc. F 137 (1990), as
  given by Antipov, DSTO-TR-0647 (1998); grazing 0.1-10 deg, 0.5-35 GHz, sea state 1-6 (its sea-state and
  grazing-angle terms with the GIT polarisation and wind-direction terms).

Inputs are plain numbers: grazing angle ``psi`` [rad], ``frequency`` [Hz], ``polarization`` 'V' or 'H', sea
state (Douglas / WMO code, may be fractional), wave heights [m], wind angle ``phi`` [rad] between the look
direction and the upwind direction (0: looking into the wind). Out-of-range inputs give a
:class:`ClutterValidityWarning` naming the model and the range, never an error.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from ..constants import C0

#: model -> (grazing [deg], frequency [GHz], sea state) validity ranges
VALIDITY = {"nrl": ((0.1, 60.0), (0.5, 35.0), (0.0, 6.0)),
            "git": ((0.1, 10.0), (1.0, 100.0), (1.0, 6.0)),
            "hybrid": ((0.1, 10.0), (0.5, 35.0), (1.0, 6.0))}
MODELS = tuple(VALIDITY)

#: NRL 2012 coefficients (c1..c5) of eq. 7 per polarisation (Gregers-Hansen & Mital 2012, Appendix B)
_NRL = {"H": (-73.00, 20.781, 7.351, 25.65, 0.00540), "V": (-50.796, 25.93, 0.7093, 21.588, 0.00211)}


class ClutterValidityWarning(UserWarning):
    """A clutter model used outside the range of the data it was fitted to."""


def _pol(polarization):
    p = polarization.upper() if isinstance(polarization, str) else polarization
    if p not in ("V", "H"):
        raise ValueError(f"polarization: must be 'V' or 'H', got {polarization!r}")
    return p


def check_validity(model, psi, frequency, sea_state):
    """Warn (:class:`ClutterValidityWarning`) where ``psi`` [rad] (scalar or array), ``frequency`` [Hz] or
    ``sea_state`` fall outside the model's validity range; returns the list of messages."""
    (g0, g1), (f0, f1), (s0, s1) = VALIDITY[model]
    psid = np.degrees(np.atleast_1d(np.asarray(psi, float)))
    fg = frequency / 1e9
    msgs = []
    if psid.size and (psid.min() < g0 - 1e-12 or psid.max() > g1 + 1e-12):
        msgs.append(f"sea.clutter: the {model} model is fitted to grazing angles {g0:g}-{g1:g} deg; the clutter "
                    f"cells span {psid.min():.3g}-{psid.max():.3g} deg")
    if not (f0 <= fg <= f1):
        msgs.append(f"sea.clutter: the {model} model is fitted to {f0:g}-{f1:g} GHz; radar.carrier_hz is "
                    f"{fg:.3g} GHz")
    if not (s0 <= sea_state <= s1):
        msgs.append(f"sea.clutter: the {model} model is fitted to sea states {s0:g}-{s1:g}; the run's sea is "
                    f"sea state {sea_state:.3g}")
    for m in msgs:
        warnings.warn(m, ClutterValidityWarning, stacklevel=3)
    return msgs


def nrl_sigma0_db(psi, frequency, polarization, sea_state):
    """NRL 2012 sigma0 [dB] (Gregers-Hansen & Mital 2012, eq. 7, coefficients c1..c5 of their Appendix B):
    c1 + c2 log10 sin(psi) + (27.5 + c3 psi_d) log10 f / (1 + 0.95 psi_d)
    + c4 (1 + SS)^(1 / (2 + 0.085 psi_d + 0.033 SS)) + c5 psi_d^2 (psi_d in degrees, f in GHz). ``psi`` [rad]
    (scalar or array), ``frequency`` [Hz], ``polarization`` 'V' or 'H', ``sea_state`` [-]."""
    c1, c2, c3, c4, c5 = _NRL[_pol(polarization)]
    psi = np.asarray(psi, float)
    a = np.degrees(psi)
    f = frequency / 1e9
    ss = float(sea_state)
    return (c1 + c2 * np.log10(np.sin(psi)) + (27.5 + c3 * a) * math.log10(f) / (1 + 0.95 * a)
            + c4 * (1 + ss) ** (1.0 / (2 + 0.085 * a + 0.033 * ss)) + c5 * a * a)


def git_wind_speed(h_av):
    """GIT wind speed U = 8.67 h_av^0.4 [m/s] from the average wave height h_av [m] (Horst et al. 1978)."""
    return 8.67 * float(h_av) ** 0.4


def git_sigma0_db(psi, frequency, polarization, h_av, phi=0.0):
    """GIT sigma0 [dB] (Horst, Dyer & Tuley 1978). ``h_av`` average wave height [m] (h_1/3 = 1.6 h_av), ``phi``
    look angle from upwind [rad]. Below 12 GHz: sigma_phi = (14.4 lambda + 5.5) psi h_av / lambda, A_i =
    sigma_phi^4 / (1 + sigma_phi^4), A_u = exp(0.2 cos(phi) (1 - 2.8 psi) (lambda + 0.015)^-0.4),
    A_w = (1.94 U / (1 + U / 15.4))^(1.1 (lambda + 0.015)^-0.4), sigma0_HH = 10 log10(3.9e-6 lambda psi^0.4 A_i A_u A_w)
    and the VV correction (1-3 GHz and 3-12 GHz branches); above 12 GHz the high-frequency branch."""
    pol = _pol(polarization)
    psi = np.asarray(psi, float)
    lam = C0 / frequency
    fg = frequency / 1e9
    h = float(h_av)
    u = git_wind_speed(h)
    sphi = (14.4 * lam + 5.5) * psi * h / lam
    ai = sphi**4 / (1 + sphi**4)
    if fg <= 12.0:
        au = np.exp(0.2 * math.cos(phi) * (1 - 2.8 * psi) * (lam + 0.015) ** -0.4)
        aw = (1.94 * u / (1 + u / 15.4)) ** (1.1 * (lam + 0.015) ** -0.4)
        hh = 10 * np.log10(3.9e-6 * lam * psi**0.4 * ai * au * aw)
        if pol == "H":
            return hh
        if fg < 3.0:
            return hh - 1.73 * math.log(h + 0.015) + 3.76 * math.log(lam) + 2.46 * np.log(psi + 1e-4) + 22.2
        return hh - 1.05 * math.log(h + 0.015) + 1.09 * math.log(lam) + 1.27 * np.log(psi + 1e-4) + 9.70
    au = np.exp(0.25 * math.cos(phi) * (1 - 2.8 * psi) * lam ** -0.33)
    aw = (1.94 * u / (1 + u / 15.4)) ** (1.93 * lam ** -0.04)
    hh = 10 * np.log10(5.78e-6 * psi**0.547 * ai * au * aw)
    if pol == "H":
        return hh
    return hh - 1.38 * math.log(h) + 3.43 * math.log(lam) + 1.31 * np.log(psi) + 18.55


def hybrid_sigma0_db(psi, frequency, polarization, sea_state, sigma_h=None, h_av=None, phi=0.0):
    """Hybrid sigma0 [dB] (Reilly & Dockery 1990): sigma_ref + K_g + K_s + K_p + K_d.

    sigma_ref = 24.4 log10 f - 65.2 (f <= 12.5 GHz) or 3.25 log10 f - 42.0 (f in GHz): VV, upwind, sea state 5,
    grazing psi_ref = 0.1 deg. K_g: 20 log10(psi / psi_ref) up to the transitional angle
    psi_t = asin(0.0632 lambda / sigma_h), 10 log10 beyond it; K_s = 5 (SS - 5); K_p: 0 for VV, the GIT HH-VV
    difference for HH; K_d = (2 + 1.7 ln(0.1 / lambda)) (cos(phi) - 1). ``sigma_h`` rms wave height [m] (default
    0.031 SS^2), ``h_av`` average wave height [m] (default 0.08 SS^2), as in Reilly & Dockery's table."""
    pol = _pol(polarization)
    psi = np.asarray(psi, float)
    lam = C0 / frequency
    fg = frequency / 1e9
    ss = float(sea_state)
    sh = 0.031 * ss**2 if sigma_h is None else float(sigma_h)
    hav = 0.08 * ss**2 if h_av is None else float(h_av)
    ref = 24.4 * math.log10(fg) - 65.2 if fg <= 12.5 else 3.25 * math.log10(fg) - 42.0
    pr = math.radians(0.1)
    pt = math.asin(min(1.0, 0.0632 * lam / sh)) if sh > 0 else math.pi / 2
    p = np.maximum(psi, 1e-12)
    if pt >= pr:
        kg = np.where(p < pr, 0.0, np.where(p <= pt, 20 * np.log10(p / pr),
                                            20 * math.log10(pt / pr) + 10 * np.log10(p / pt)))
    else:
        kg = np.where(p < pr, 0.0, 10 * np.log10(p / pr))
    ks = 5.0 * (ss - 5.0)
    if pol == "V":
        kp = 0.0
    elif fg < 3.0:
        kp = 1.73 * math.log(hav + 0.015) - 3.76 * math.log(lam) - 2.46 * np.log(p + 1e-4) - 22.2
    elif fg <= 12.0:
        kp = 1.05 * math.log(hav + 0.015) - 1.09 * math.log(lam) - 1.27 * np.log(p + 1e-4) - 9.70
    else:
        kp = 1.38 * math.log(max(hav, 1e-6)) - 3.43 * math.log(lam) - 1.31 * np.log(p) - 18.55
    kd = (2 + 1.7 * math.log(0.1 / lam)) * (math.cos(phi) - 1)
    return ref + kg + ks + kp + kd


def sea_state_of(hs):
    """Fractional sea state of a significant wave height ``hs`` [m]: linear between the representative heights
    of the WMO table (:mod:`shipsim.sea.seastate`), so a table row's height gives its code exactly."""
    from ..sea.seastate import SEA_STATES

    codes = sorted(SEA_STATES)
    hs_tab = [SEA_STATES[c].hs for c in codes]
    return float(np.interp(float(hs), hs_tab, codes))


def sigma0(model, psi, frequency, polarization, sea_state, hs, phi=0.0, warn=True):
    """sigma0 [m^2/m^2] of ``model`` ('nrl', 'git', 'hybrid') at grazing ``psi`` [rad] for a sea of sea state
    ``sea_state`` (may be fractional) and significant wave height ``hs`` [m]; ``phi`` look angle from upwind
    [rad]. GIT takes h_av = hs / 1.6; Hybrid sigma_h = hs / 4 (the run's own sea). ``warn``: check validity."""
    if model not in VALIDITY:
        raise ValueError(f"model: must be one of {list(MODELS)}, got {model!r}")
    if warn:
        check_validity(model, psi, frequency, sea_state)
    if model == "nrl":
        db = nrl_sigma0_db(psi, frequency, polarization, sea_state)
    elif model == "git":
        if hs <= 0:
            return np.zeros_like(np.asarray(psi, float))
        db = git_sigma0_db(psi, frequency, polarization, hs / 1.6, phi)
    else:
        if sea_state <= 0 or hs <= 0:
            return np.zeros_like(np.asarray(psi, float))
        db = hybrid_sigma0_db(psi, frequency, polarization, sea_state, sigma_h=hs / 4, h_av=hs / 1.6, phi=phi)
    return 10.0 ** (np.asarray(db, float) / 10.0)
