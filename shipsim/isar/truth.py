"""The truth of an ISAR window: what the image must show, from the ship's motion and its scatterers' positions.

For a window of pulses, with u the unit line of sight from the radar to the ship's reference point at the window
centre and Omega the ship's earth-frame angular velocity averaged over the window [rad/s]:

* the effective rotation vector Omega_eff = Omega - (Omega . u) u (the part of the rotation perpendicular to the line
  of sight: the rotation about u turns scatterers at constant range and makes no Doppler);
* the image-plane normal n = Omega_eff / |Omega_eff|;
* the cross-range axis c = Omega_eff x u / |Omega_eff| = n x u;
* a point at r from the reference point moves with v = Omega x r, so its range rate is
  dR/dt = u . (Omega x r) = -|Omega_eff| (r . c) and its Doppler f_D = -(2/lambda) dR/dt = 2 |Omega_eff| x / lambda with
  x = r . c its cross-range: the Doppler scale is 2 |Omega_eff| / lambda [Hz/m];
* its range offset y = r . u has chirp rate df_D/dt = 2 |Omega_eff|^2 y / lambda for a steady rotation
  (:mod:`shipsim.isar.scaling` measures |Omega_eff| from it);
* the resolutions: range c0 / (2 B) (times the taper's broadening), cross-range lambda / (2 delta_theta) with
  delta_theta = |Omega_eff| T the angle turned over the window of T = N / PRF;
* the view type: 'top' when n is within ``view_tolerance`` of the ship's vertical (yaw-driven), 'side' when it lies
  within ``view_tolerance`` of the deck plane (roll or pitch driven), 'oblique' between, 'none' when
  |Omega_eff| <= ``min_fraction`` |Omega| (the rotation is along the line of sight: no image; pitch seen broadside,
  roll bow-on).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: view types of :func:`view_type`
VIEW_TYPES = ("top", "side", "oblique", "none")


@dataclass(frozen=True)
class WindowTruth:
    """The truth of one imaging window (module docstring). Vectors are earth frame [3].

    ``start``, ``length`` [pulses]; ``centre`` index of the centre pulse (start + length // 2) and its time
    ``t_centre`` [s]; ``duration`` T = length / PRF [s]; ``omega`` mean angular velocity [rad/s]; ``omega_eff``
    [rad/s]; ``los`` u; ``normal`` n (zeros when 'none'); ``cross_axis`` c (zeros when 'none'); ``doppler_scale``
    2 |Omega_eff| / lambda [Hz/m]; ``delta_theta`` |Omega_eff| T [rad]; ``cross_range_resolution`` lambda / (2
    delta_theta) [m] (inf when 'none'); ``view`` one of :data:`VIEW_TYPES`; ``vertical`` the ship's body z axis at
    the centre; ``range`` one-way range of each scatterer [m] [N]; ``range_offset`` (p - ref) . u [m] [N];
    ``cross_range`` (p - ref) . c [m] [N]; ``doppler`` predicted Doppler 2 |Omega_eff| x / lambda [Hz] [N];
    ``doppler_exact`` -(2/lambda) (dR_i/dt - dR_ref/dt) at the centre [Hz] [N] (NaN without velocities);
    ``reference_range`` one-way range of the reference point [m]; ``steadiness`` std / mean of Omega(t) . n over
    the window [-] (0 for a steady rotation; inf when 'none')."""

    start: int
    length: int
    centre: int
    t_centre: float
    duration: float
    omega: np.ndarray
    omega_eff: np.ndarray
    los: np.ndarray
    normal: np.ndarray
    cross_axis: np.ndarray
    doppler_scale: float
    delta_theta: float
    cross_range_resolution: float
    view: str
    vertical: np.ndarray
    range: np.ndarray
    range_offset: np.ndarray
    cross_range: np.ndarray
    doppler: np.ndarray
    doppler_exact: np.ndarray
    reference_range: float
    steadiness: float

    @property
    def omega_eff_magnitude(self):
        """|Omega_eff| [rad/s]."""
        return float(np.linalg.norm(self.omega_eff))


def _dot3(a, v):
    """a . v over the last axis of ``a`` [..., 3] with ``v`` [3], written out (elementwise products and sums: the same
    operations whatever the BLAS threads)."""
    a = np.asarray(a, float)
    return a[..., 0] * v[0] + a[..., 1] * v[1] + a[..., 2] * v[2]


def effective_rotation(omega, los):
    """Omega_eff = Omega - (Omega . u) u [rad/s] [..., 3] of angular velocities ``omega`` [rad/s] [..., 3] and unit
    lines of sight ``los`` [..., 3] (broadcast)."""
    omega = np.asarray(omega, float)
    u = np.asarray(los, float)
    return omega - np.sum(omega * u, axis=-1, keepdims=True) * u


def view_type(normal, vertical, omega_eff_magnitude, omega_magnitude, view_tolerance=math.radians(30.0),
              min_fraction=0.05):
    """'top', 'side', 'oblique' or 'none' (module docstring) of the image-plane ``normal`` [3] against the ship's
    ``vertical`` [3] (unit vectors), with |Omega_eff| and |Omega| [rad/s]; ``view_tolerance`` [rad];
    ``min_fraction`` [-]."""
    if not (0 < view_tolerance < math.pi / 4):
        raise ValueError(f"view_tolerance: must be in (0, pi/4) rad, got {view_tolerance!r}")
    if omega_magnitude <= 0 or omega_eff_magnitude <= min_fraction * omega_magnitude:
        return "none"
    cos_v = abs(float(np.dot(normal, vertical)))
    if cos_v >= math.cos(view_tolerance):
        return "top"
    if cos_v <= math.sin(view_tolerance):
        return "side"
    return "oblique"


def window_truth(t, omega, reference, rotation, positions, radar_position, wavelength, start=0, length=None,
                 velocities=None, reference_velocity=None, view_tolerance=math.radians(30.0), min_fraction=0.05):
    """The :class:`WindowTruth` of the window ``start`` .. ``start + length`` of a record.

    ``t`` pulse times [s] [P]; ``omega`` earth-frame angular velocity [rad/s] [P, 3]; ``reference`` the ship's
    reference point [m] [P, 3]; ``rotation`` body-to-earth [P, 3, 3]; ``positions`` the scatterers' earth positions
    [m] [P, N, 3]; ``radar_position`` [m] [3]; ``wavelength`` [m]; ``length`` [pulses] (None: to the end);
    ``velocities`` [m/s] [P, N, 3] and ``reference_velocity`` [m/s] [P, 3] (optional, for ``doppler_exact``).
    Only the window's rows are read, so the arrays may also be those of the window alone with ``start`` = 0."""
    t = np.asarray(t, float)
    npulses = t.size
    length = npulses - start if length is None else int(length)
    if not (0 <= start and length >= 2 and start + length <= npulses):
        raise ValueError(f"length: window {start}..{start + length} must hold >= 2 pulses inside the record of "
                         f"{npulses}, got start {start}, length {length}")
    if wavelength <= 0:
        raise ValueError(f"wavelength: must be > 0, got {wavelength!r}")
    sl = slice(start, start + length)
    mid = start + length // 2
    rp = np.asarray(radar_position, float)
    ref = np.asarray(reference, float)
    d = ref[mid] - rp
    rref = float(np.linalg.norm(d))
    u = d / rref
    om = np.asarray(omega, float)
    w_mean = om[sl].mean(axis=0)
    w_eff = effective_rotation(w_mean, u)
    mag, mag_all = float(np.linalg.norm(w_eff)), float(np.linalg.norm(w_mean))
    vertical = np.asarray(rotation, float)[mid][:, 2]
    view = view_type(w_eff / mag if mag > 0 else w_eff, vertical, mag, mag_all, view_tolerance, min_fraction)
    dt = float(np.median(np.diff(t))) if npulses > 1 else 1.0
    duration = length * dt
    p = np.asarray(positions, float)[mid]
    rel = p - ref[mid]
    rng = np.linalg.norm(p - rp, axis=1)
    if view == "none":
        n = c = np.zeros(3)
        steady = math.inf
    else:
        n = w_eff / mag
        c = np.cross(n, u)
        proj = om[sl, 0] * n[0] + om[sl, 1] * n[1] + om[sl, 2] * n[2]  # written out: no BLAS thread split
        steady = float(np.std(proj) / abs(np.mean(proj)))
    x = _dot3(rel, c)
    dop_exact = np.full(p.shape[0], np.nan)
    if velocities is not None and reference_velocity is not None:
        ui = (p - rp) / rng[:, None]
        v = np.asarray(velocities, float)[mid]
        dop_exact = -(2 / wavelength) * (np.sum(ui * v, axis=1) - float(_dot3(np.asarray(reference_velocity)[mid], u)))
    dtheta = mag * duration
    return WindowTruth(start=int(start), length=int(length), centre=int(mid), t_centre=float(t[mid]),
                       duration=duration, omega=w_mean, omega_eff=w_eff, los=u, normal=n, cross_axis=c,
                       doppler_scale=2 * mag / wavelength, delta_theta=dtheta,
                       cross_range_resolution=wavelength / (2 * dtheta) if dtheta > 0 else math.inf, view=view,
                       vertical=vertical, range=rng, range_offset=_dot3(rel, u), cross_range=x,
                       doppler=2 * mag * x / wavelength, doppler_exact=dop_exact, reference_range=rref,
                       steadiness=steady)


def truth_from_motion(track, series, body_points, radar_position, wavelength, start=0, length=None, **kw):
    """:func:`window_truth` from a :class:`shipsim.ship.kinematics.ShipTrack`, a
    :class:`shipsim.motion.synthesis.MotionSeries` and the scatterers' body-frame positions [m] [N, 3] (the poses
    computed by :func:`shipsim.ship.kinematics.scatterer_states` for the window only)."""
    from ..ship.kinematics import scatterer_states

    npulses = series.t.size
    length = npulses - start if length is None else int(length)
    if not (0 <= start and length >= 2 and start + length <= npulses):
        raise ValueError(f"length: window {start}..{start + length} must hold >= 2 pulses inside the record of "
                         f"{npulses}, got start {start}, length {length}")
    sl = slice(start, start + length)
    pos, vel, ref, vref, R, w = scatterer_states(track, series, body_points, sl, angular=True)
    return dataclass_replace(window_truth(series.t[sl], w, ref, R, pos, radar_position, wavelength, 0, length,
                                          vel, vref, **kw), start)


def dataclass_replace(truth, start):
    """``truth`` of a window computed on its own rows, renumbered to start at pulse ``start`` of the record."""
    import dataclasses

    return dataclasses.replace(truth, start=int(start), centre=int(start + truth.centre))


def omega_eff_series(track, series, radar_position):
    """Omega_eff(t) [rad/s] [P, 3] of every pulse of a motion series (line of sight to the reference point at each
    pulse): the input of the motion-based window selection (:func:`shipsim.isar.selection.select_by_motion`)."""
    from ..ship.kinematics import angular_velocity, scatterer_states

    d, v = series.displacement, series.velocity
    w = angular_velocity(d[3], d[4], track.course + d[5], v[3], v[4], v[5])
    ref = scatterer_states(track, series, np.zeros((1, 3)))[2]
    los = ref - np.asarray(radar_position, float)[None, :]
    los /= np.linalg.norm(los, axis=1, keepdims=True)
    return effective_rotation(w, los)


def omega_eff_samples(plan, motion, motion_rate, every=10):
    """(t [s] [P'], |Omega_eff(t)| [rad/s] [P']) of a case's motion at every ``every``-th pulse (the ISAR window
    selection figure): ``plan`` a :class:`shipsim.pipeline.plan.Plan`, ``motion``, ``motion_rate`` [6, P] (SI)."""
    from ..motion.synthesis import MotionSeries

    sl = slice(None, None, every)
    m = np.asarray(motion)[:, sl]
    s = MotionSeries(plan.t[sl], m, np.asarray(motion_rate)[:, sl], np.zeros_like(m), ())
    return plan.t[sl], np.linalg.norm(omega_eff_series(plan.track, s, plan.radar.position), axis=1)
