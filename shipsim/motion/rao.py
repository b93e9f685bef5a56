"""Response Amplitude Operators (paper eq. 4-5): complex motion per unit wave amplitude.

Convention (docs/conventions.md): H_i(omega, chi) multiplies the wave a exp(+j(omega_e t + eps)) whose crest is at
the ship's reference point at t = 0; chi = 0 is head seas. Units: heave, surge, sway [m/m]; roll, pitch, yaw [rad/m].

Two sources:

* :class:`ClosedFormRAO` -- from main particulars.
  Heave and pitch: the closed-form box-ship expressions of Jensen, Mansour & Olsen (2004), Ocean Eng. 31, 61-85
  (``Phi_w = eta F``, ``Phi_theta = eta G``), with the complex 1-DOF dynamic factor whose modulus is their eta and the
  complex excitation whose modulus is their f, (1 - kT) + j A^2/(k B alpha^3) (Froude-Krylov less added mass, plus
  the damping force of the water's vertical velocity): in long waves the two damping phases cancel, and heave
  follows the elevation, pitch the wave slope. No diffraction: see docs/models.md for the measured limits. The Smith factor uses the full wave number, kappa = exp(-k T) (pressure decays
  with k, not with its longitudinal component).
  Roll: the effective-wave-slope model (Lewis ed., Principles of Naval Architecture vol. III, 1989, ch. 8): the roll
  moment is the hydrostatic restoring times the wave slope across the ship, reduced by the Smith factor and by the
  averaging of the slope over the waterplane (sinc over length and over beam), driving a 1-DOF oscillator of natural
  period ``roll_period`` and damping ratio ``roll_damping`` at the encounter frequency.
  Yaw: the Froude-Krylov yaw moment of a box of length L, breadth Cb B and draught T in closed form, on an
  inertia of 2 I_zz (I_zz = m (0.25 L)^2, added inertia taken equal) held by a course-keeping restoring of natural
  period ``yaw_period`` and damping ratio ``yaw_damping`` (an autopilot; without it yaw is unbounded as
  omega_e -> 0).
  Surge and sway: not given by these sources (zero).
* :class:`TableRAO` -- a CSV table, interpolated in real and imaginary parts over frequency and heading.
"""

from __future__ import annotations

import csv
import hashlib
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..constants import G, RHO_SEAWATER
from ..errors import ConfigError, caused_by_ctrl_c, check_positive, short_repr

DOFS = ("surge", "sway", "heave", "roll", "pitch", "yaw")
ROTATIONS = ("roll", "pitch", "yaw")


def _number(name, value):
    """float(value), or a ValueError naming ``name``."""
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: must be a number, got {short_repr(value)}") from None


@dataclass(frozen=True)
class ShipParticulars:
    """Main particulars of a ship [SI].

    length: waterline length L [m]; beam: B [m]; draught: T [m]; block_coefficient: Cb [-];
    gm: transverse metacentric height [m]; roll_period: natural roll period [s] (None: the IMO 2008 Intact
    Stability Code estimate, see :attr:`roll_natural_period`); roll_damping: roll damping ratio [-]; yaw_period, yaw_damping: course-keeping
    restoring [s], [-]; name/source: documentation.
    """

    name: str
    length: float
    beam: float
    draught: float
    block_coefficient: float
    gm: float
    roll_period: float | None = None
    roll_damping: float = 0.1
    yaw_period: float = 30.0
    yaw_damping: float = 0.7
    max_speed: float | None = None
    source: str = ""

    def __post_init__(self):
        """Validate the particulars: ``ValueError`` naming the field (never a config key)."""
        for k in ("length", "beam", "draught", "gm", "yaw_period"):
            check_positive(k, getattr(self, k))
        if not (0.2 <= _number("block_coefficient", self.block_coefficient) <= 1.0):
            raise ValueError(f"block_coefficient: must be in [0.2, 1], got {short_repr(self.block_coefficient)}")
        for k in ("roll_damping", "yaw_damping"):
            v = getattr(self, k)
            if not (0.0 < _number(k, v) < 2.0):
                raise ValueError(f"{k}: damping ratio must be in (0, 2), got {short_repr(v)}")
        if self.roll_period is not None:
            check_positive("roll_period", self.roll_period)

    @property
    def displacement(self):
        """Displaced mass [kg]."""
        return RHO_SEAWATER * self.block_coefficient * self.length * self.beam * self.draught

    @property
    def roll_natural_period(self):
        """Natural roll period [s]: given, or the IMO estimate T = 2 C B / sqrt(GM) with
        C = 0.373 + 0.023 B/T - 0.043 L/100 (B, T, L, GM in m; IMO 2008 Intact Stability Code, MSC.267(85),
        Part A 2.3.4, the weather criterion). The estimate is empirical and includes the added inertia of the
        water; for the LCU 1610 it gives 4.70 s, where a dry roll radius of 0.40 B without added inertia would give
        4.08 s (docs/models.md, "Roll natural period")."""
        if self.roll_period is not None:
            return float(self.roll_period)
        c = 0.373 + 0.023 * self.beam / self.draught - 0.043 * self.length / 100.0
        return 2.0 * c * self.beam / math.sqrt(self.gm)


#: The default ship: a US Navy LCU 1610-class landing craft utility. Main particulars from the US Navy fact file
#: "Landing Craft, Utility (LCU)" and Jane's Fighting Ships: length overall 41.1 m (134.9 ft), beam 8.8 m (29 ft),
#: full-load displacement 375 long tons (381 t), draught about 1.9 m, 11 kn. The waterline length 39 m and
#: Cb = 0.57 are chosen so that rho Cb L B T = 381 t. GM = 3.0 m and roll damping 0.10 are engineering estimates
#: for a shallow, wide, hard-chined hull (not published); with the IMO estimate they give a 4.70 s roll period.
LCU_1610 = ShipParticulars(
    name="LCU 1610 landing craft utility",
    length=39.0, beam=8.8, draught=1.9, block_coefficient=0.57, gm=3.0,
    roll_period=None, roll_damping=0.10, yaw_period=30.0, yaw_damping=0.7,
    max_speed=11 * 1852 / 3600,
    source="US Navy fact file LCU 1610; Jane's Fighting Ships; GM and damping estimated",
)


def _sinc(x):
    """sin(x)/x with the limit 1 at 0 (numpy's sinc is normalised by pi)."""
    return np.sinc(np.asarray(x) / np.pi)


def _first_moment(a, length):
    """int_{-l/2}^{l/2} x exp(-j a x) dx = j (l^2/2) (cos u - sinc u) / u, u = a l / 2 (series near u = 0)."""
    u = 0.5 * np.asarray(a, dtype=float) * length
    with np.errstate(divide="ignore", invalid="ignore"):
        usafe = np.where(np.abs(u) > 1e-3, u, 1.0)
        q = np.where(np.abs(u) > 1e-3, (np.cos(u) - _sinc(u)) / usafe, -u / 3.0)
    return 1j * 0.5 * length * length * q


def box_yaw_moment(k, cos_mu, sin_mu, length, breadth, draught):
    """Froude-Krylov yaw moment [N m per m of wave amplitude] on a box of ``length`` x ``breadth`` x ``draught``
    [m] centred at the origin (waterline z = 0), in the deep-water wave Re{exp(j(w t - k x cos mu - k y sin mu))}:
    N = int (x F_y - y F_x) over the wetted faces, from the side walls (F_y) and the bow and stern faces (F_x).
    ``k`` [rad/m]; cos_mu, sin_mu: direction of travel of the wave relative to the bow."""
    k = np.asarray(k, dtype=float)
    kx, ky = k * cos_mu, k * sin_mu
    with np.errstate(divide="ignore", invalid="ignore"):
        depth = np.where(k > 0, -np.expm1(-k * draught) / np.where(k > 0, k, 1.0), draught)  # int e^{kz} dz
    rg = RHO_SEAWATER * G * depth
    sides = 2j * np.sin(0.5 * ky * breadth) * _first_moment(kx, length)  # int x [p(y=-b) - p(y=+b)] dx
    ends = -2j * np.sin(0.5 * kx * length) * _first_moment(ky, breadth)  # int y [p(x=+l/2) - p(x=-l/2)] dy
    return rg * (sides + ends)


def _dyn(r, zeta):
    """Complex 1-DOF dynamic factor 1 / (1 - r^2 + 2 j zeta r) for signed frequency ratio r."""
    return 1.0 / (1.0 - r * r + 2j * zeta * r)


class ClosedFormRAO:
    """Closed-form RAOs from main particulars (see module docstring for the models and sources).

    Call ``rao(omega, chi, speed)`` -> dict DOF -> complex ndarray with the broadcast shape of omega and chi.
    ``omega`` wave frequency [rad/s], ``chi`` encounter angle [rad], ``speed`` [m/s].
    """

    dofs = DOFS

    def __init__(self, ship: ShipParticulars):
        self.ship = ship

    def __call__(self, omega, chi, speed):
        s = self.ship
        w, chi = np.broadcast_arrays(np.asarray(omega, dtype=float), np.asarray(chi, dtype=float))
        L, B0, T, cb = s.length, s.beam, s.draught, s.block_coefficient
        Bb = cb * B0  # JMO equivalent box breadth
        k = w * w / G
        we = w + k * speed * np.cos(chi)  # encounter frequency, signed
        cos_mu = -np.cos(chi)  # direction of travel of the wave relative to the bow (mu = pi - chi)
        sin_mu = np.sin(chi)
        ke = k * np.abs(cos_mu)
        kappa = np.exp(-k * T)
        with np.errstate(divide="ignore", invalid="ignore"):
            alpha = np.where(w > 0, we / np.where(w > 0, w, 1.0), 1.0)
        a2 = alpha * alpha
        x = 0.5 * k * Bb * a2
        expo = np.exp(-2.0 * k * T * a2)
        # A^2/(k B alpha^2) and A^2/(k B alpha^3) of JMO, written without 0/0 (A = 2 sin(x) exp(-k T alpha^2))
        damp2 = 2.0 * np.sin(x) * _sinc(x) * expo
        damp3 = k * Bb * alpha * _sinc(x) ** 2 * expo
        # the complex excitation whose modulus is JMO's f: Froude-Krylov minus added mass, (1 - kT), plus the
        # damping force of the water's vertical velocity, j A^2/(k B alpha^3) (odd in alpha, like the damping of
        # the dynamic factor h). Keeping only |f| while h keeps its damping phase made heave and pitch lag the wave
        # by ~kB (37 deg at the sea-state-4 peak against a BEM solution); with both phases they cancel in long waves.
        f = (1.0 - k * T) + 1j * damp3
        # complex dynamic factor, |h| = eta of JMO; damping term odd in omega_e so H(-w_e) = conj H(w_e)
        h = 1.0 / (1.0 - 2.0 * k * T * a2 + 1j * np.sign(alpha) * damp2)
        sig = 0.5 * ke * L
        Fx = kappa * f * _sinc(sig)
        # G = kappa f (6/L)(1/sig)(sin sig/sig - cos sig) = kappa f ke * g1(sig), g1 -> 1 at 0
        with np.errstate(divide="ignore", invalid="ignore"):
            g1 = np.where(np.abs(sig) > 1e-4, 3.0 * (_sinc(sig) - np.cos(sig)) / np.where(np.abs(sig) > 1e-4, sig, 1.0) ** 2,
                          1.0 - sig**2 / 10.0)
        Gx = kappa * f * ke * g1
        heave = Fx * h
        # pitch > 0 bow down; quasi-static pitch = -(wave slope along x) = -(-j k cos_mu) = +j k cos_mu
        pitch = 1j * np.sign(cos_mu) * Gx * h
        # roll: effective wave slope across the ship; roll > 0 lowers starboard = port up = slope_y
        # slope_y of Re{e^{j(w t - k y sin mu)}} = -j k sin_mu
        wn = 2 * math.pi / s.roll_natural_period
        slope_red = kappa * _sinc(0.5 * k * L * cos_mu) * _sinc(0.5 * k * B0 * sin_mu)
        roll = -1j * k * sin_mu * slope_red * _dyn(we / wn, s.roll_damping)
        # yaw: Froude-Krylov moment of a box (breadth Cb B) / (2 Izz) with course-keeping restoring
        m = s.displacement
        izz2 = 2.0 * m * (0.25 * L) ** 2
        n_yaw = box_yaw_moment(k, cos_mu, sin_mu, L, Bb, T)
        wy = 2 * math.pi / s.yaw_period
        yaw = n_yaw / (izz2 * wy * wy) * _dyn(we / wy, s.yaw_damping)
        zero = np.zeros_like(heave)
        out = {"surge": zero, "sway": zero.copy(), "heave": heave, "roll": roll, "pitch": pitch, "yaw": yaw}
        for key, v in out.items():
            out[key] = np.where(w > 0, v, (1.0 + 0j) if key == "heave" else 0j)
        return out


#: largest RAO amplitude a table may give [m/m or rad/m] (573 deg/m; real ships stay far below)
MAX_RAO_AMPLITUDE = 10.0
_FREQ_COLS = {"omega_rad_s": 1.0, "frequency_hz": 2 * math.pi, "period_s": None}
_AMP_COLS = ("amplitude_si", "amplitude_deg_per_m")
_PHASE_COLS = {"phase_deg": math.pi / 180, "phase_rad": 1.0}


@dataclass(frozen=True)
class TableRAO:
    """RAOs from a table, interpolated bilinearly in real and imaginary parts over (omega, heading).

    ``omega`` [rad/s] shape [Nw] ascending; ``heading`` [rad] shape [Nh] ascending in [0, 2 pi) (periodic);
    ``values`` dict DOF -> complex [Nh, Nw]. Outside the table: below the lowest frequency the RAO is blended
    linearly to its static limit at omega = 0 (heave 1, other DOFs 0); above the highest it tapers to zero as
    (omega_max/omega)^4. DOFs absent from the table are zero.

    Optional speed dimension: ``speed`` [m/s] shape [Ns] ascending and ``values`` DOF -> complex [Ns, Nh, Nw];
    the RAO is then interpolated linearly in speed (held constant outside [speed[0], speed[-1]]). Without it
    (``speed`` None) the table holds one speed and the ``speed`` argument of the call is ignored.

    Frozen, its arrays read-only copies (one table is shared by every plan of a process that loads it).
    """

    omega: np.ndarray
    heading: np.ndarray
    values: Mapping[str, np.ndarray]
    source: str = ""
    dofs: tuple[str, ...] = field(default=DOFS)
    speed: np.ndarray | None = None

    def __post_init__(self):
        from ..frozen import FrozenMap, frozen_array

        object.__setattr__(self, "omega", frozen_array(self.omega, float))
        object.__setattr__(self, "heading", frozen_array(self.heading, float))
        object.__setattr__(self, "values", FrozenMap(self.values))
        if self.speed is not None:
            object.__setattr__(self, "speed", frozen_array(self.speed, float))

    def _interp(self, vals, w, chi, static=0j):
        om = np.concatenate([[0.0], self.omega])
        static = np.full((vals.shape[0], 1), static, dtype=complex)
        v = np.concatenate([static, vals], axis=1)
        hd = self.heading
        if hd.size == 1:
            hd2 = np.array([hd[0], hd[0] + 2 * np.pi])
            v = np.concatenate([v, v], axis=0)
        else:
            hd2 = np.concatenate([hd, [hd[0] + 2 * np.pi]])
            v = np.concatenate([v, v[:1]], axis=0)
        c = np.mod(chi - hd2[0], 2 * np.pi) + hd2[0]
        ih = np.clip(np.searchsorted(hd2, c, side="right") - 1, 0, hd2.size - 2)
        th = (c - hd2[ih]) / (hd2[ih + 1] - hd2[ih])
        wc = np.clip(w, 0.0, om[-1])
        iw = np.clip(np.searchsorted(om, wc, side="right") - 1, 0, om.size - 2)
        tw = (wc - om[iw]) / (om[iw + 1] - om[iw])
        out = ((1 - th) * ((1 - tw) * v[ih, iw] + tw * v[ih, iw + 1])
               + th * ((1 - tw) * v[ih + 1, iw] + tw * v[ih + 1, iw + 1]))
        with np.errstate(divide="ignore"):
            taper = np.where(w > om[-1], (om[-1] / np.maximum(w, 1e-300)) ** 4, 1.0)
        return out * taper

    def _speed_weights(self, speed):
        """Hat-function weights [Ns, ...] of linear interpolation in speed (clamped at the ends)."""
        sp = np.asarray(self.speed, dtype=float)
        u = np.clip(np.asarray(speed, dtype=float), sp[0], sp[-1])
        if sp.size == 1:
            return np.ones((1,) + u.shape)
        i = np.clip(np.searchsorted(sp, u, side="right") - 1, 0, sp.size - 2)
        t = (u - sp[i]) / (sp[i + 1] - sp[i])
        wts = np.zeros((sp.size,) + u.shape)
        for k in range(sp.size):
            wts[k] = np.where(i == k, 1 - t, 0.0) + np.where(i + 1 == k, t, 0.0)
        return wts

    def __call__(self, omega, chi, speed=0.0):
        if self.speed is None:
            w, chi = np.broadcast_arrays(np.asarray(omega, dtype=float), np.asarray(chi, dtype=float))
        else:
            w, chi, speed = np.broadcast_arrays(np.asarray(omega, dtype=float), np.asarray(chi, dtype=float),
                                                np.asarray(speed, dtype=float))
            wts = self._speed_weights(speed)
        out = {}
        for d in DOFS:
            if d not in self.values:
                out[d] = np.zeros(w.shape, dtype=complex)
                continue
            static = 1.0 + 0j if d == "heave" else 0j
            if self.speed is None:
                out[d] = self._interp(self.values[d], w, chi, static)
            else:
                acc = np.zeros(w.shape, dtype=complex)
                for k in range(len(self.speed)):
                    if np.any(wts[k]):
                        acc = acc + wts[k] * self._interp(self.values[d][k], w, chi, static)
                out[d] = acc
        return out


def load_rao_table(path, _fast=True):
    """Read an RAO table from CSV. Errors name the file, the line and the column.

    Columns (header row, units in the names):
    one frequency column ``omega_rad_s`` | ``frequency_hz`` | ``period_s``; ``heading_deg`` (encounter angle chi,
    0 = head seas, docs/conventions.md); ``dof`` (surge, sway, heave, roll, pitch, yaw); one amplitude column
    ``amplitude_si`` (m/m for translations, rad/m for rotations) | ``amplitude_deg_per_m`` (rotations in deg/m,
    translations in m/m); one phase column ``phase_deg`` | ``phase_rad`` (relative to the wave crest at the
    reference point, exp(+j omega t)). Every (dof, heading) must give the same strictly increasing frequencies.
    Optional ``speed_m_s`` column (ship speed [m/s]): one block per speed, every speed with the same frequencies,
    headings and DOFs; the table is then interpolated linearly in speed (``TableRAO.speed``).

    A well-formed table is read by a vectorised path (the packaged BEM table has ~25 000 rows); anything it does
    not accept goes through the row-by-row reader, which gives the error message (``_fast=False`` forces it).
    A table read once is kept in the verified array cache (:mod:`shipsim.cache`, namespace ``rao_tables``) under
    the SHA-256 of the file's bytes and of this module's code, so a run does not parse the same CSV again (the
    packaged table took about 0.1 s a run to parse); only a table that parsed is stored.
    """
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: RAO table not found")
    if not _fast:
        return _read_rao_table(path, _fast)
    from .. import cache

    data = path.read_bytes()  # read once: the key and the parse see the same bytes
    try:
        key = cache.key_of({"table": hashlib.sha256(data).hexdigest(), "code": cache.code_digest(Path(__file__))})
        table = _table_from_arrays(cache.load("rao_tables", key), path)
    except (OSError, RuntimeError) as e:  # no source to digest, no home folder for the cache: parse, store nothing
        if caused_by_ctrl_c(e):  # a Ctrl-C that arrived wrapped
            raise
        return _read_rao_table(path, _fast, data)
    if table is None:
        table = _read_rao_table(path, _fast, data)
        cache.store("rao_tables", key, _table_arrays(table))
    return table


def _table_arrays(table):
    """A TableRAO as plain arrays for :mod:`shipsim.cache` (the DOFs' order as indices into DOFS)."""
    out = {"omega": table.omega, "heading": table.heading,
           "dofs": np.array([DOFS.index(d) for d in table.values], dtype=np.int64)}
    if table.speed is not None:
        out["speed"] = table.speed
    out.update({f"values_{d}": v for d, v in table.values.items()})
    return out


def _table_from_arrays(arrays, path):
    """The TableRAO of :func:`_table_arrays`' arrays, or None for a miss (no entry, or one whose arrays are not a
    consistent table)."""
    if arrays is None:
        return None
    try:
        omega, heading, speed = arrays["omega"], arrays["heading"], arrays.get("speed")
        if arrays["dofs"].size == 0 or np.any(arrays["dofs"] < 0):
            return None
        dofs = [DOFS[int(i)] for i in arrays["dofs"]]
        values = {d: arrays[f"values_{d}"] for d in dofs}
    except (KeyError, IndexError, ValueError, TypeError):
        return None
    lead = () if speed is None else (speed.size,)
    want = lead + (heading.size, omega.size)
    if (omega.ndim != 1 or heading.ndim != 1 or (speed is not None and speed.ndim != 1) or len(set(dofs)) != len(dofs)
            or any(v.dtype.kind != "c" or v.shape != want for v in values.values())):
        return None
    return TableRAO(omega, heading, values, source=str(path), speed=speed)


def _read_rao_table(path, _fast=True, data=None):
    """:func:`load_rao_table` without the cache: parse the file (``path`` a Path to a file), or its bytes ``data``
    when the caller has read them (split into lines as the file would be)."""
    import io

    try:
        # a spreadsheet's byte-order mark is accepted
        fh = path.open(newline="", encoding="utf-8-sig") if data is None else \
            io.StringIO(data.decode("utf-8-sig"), newline="")
        with fh:
            lines = [row for row in fh if row.strip() and not row.lstrip().startswith("#")]
    except UnicodeDecodeError:
        raise ConfigError(f"{path}: not a text CSV file in UTF-8") from None
    if not lines:
        raise ConfigError(f"{path}: RAO table is empty")
    head = [h.strip() for h in next(csv.reader(lines[:1]))]
    dup = sorted({h for h in head if head.count(h) > 1})
    if dup:
        raise ConfigError(f"{path}:1: duplicated column {dup[0]!r} in header {head}")
    fcol = [c for c in head if c in _FREQ_COLS]
    acol = [c for c in head if c in _AMP_COLS]
    pcol = [c for c in head if c in _PHASE_COLS]
    for need, found in (("a frequency column (omega_rad_s, frequency_hz or period_s)", fcol),
                        ("an amplitude column (amplitude_si or amplitude_deg_per_m)", acol),
                        ("a phase column (phase_deg or phase_rad)", pcol)):
        if len(found) != 1:
            raise ConfigError(f"{path}: header must have exactly one {need}, got columns {head}")
    for c in ("heading_deg", "dof"):
        if c not in head:
            raise ConfigError(f"{path}: missing column '{c}' in header {head}")
    idx = {c: head.index(c) for c in head}
    has_speed = "speed_m_s" in head
    if _fast:
        table = _load_fast(path, head, lines[1:], fcol[0], acol[0], pcol[0], has_speed)
        if table is not None:
            return table
    rows = list(csv.reader(lines))
    data = {}
    raw_heading = {}
    for lineno, row in enumerate(rows[1:], start=2):
        if len(row) != len(head):
            raise ConfigError(f"{path}:{lineno}: expected {len(head)} fields, got {len(row)}")
        dof = row[idx["dof"]].strip().lower()
        if dof not in DOFS:
            raise ConfigError(f"{path}:{lineno}: dof must be one of {list(DOFS)}, got {row[idx['dof']]!r}")
        vals = {}
        for c in (fcol[0], "heading_deg", acol[0], pcol[0]) + (("speed_m_s",) if has_speed else ()):
            try:
                v = float(row[idx[c]])
            except ValueError:
                raise ConfigError(f"{path}:{lineno}: column {c} is not a number: {row[idx[c]]!r}") from None
            if not math.isfinite(v):
                raise ConfigError(f"{path}:{lineno}: column {c} is not finite: {row[idx[c]]!r}")
            vals[c] = v
        fv = vals[fcol[0]]
        if fv <= 0:
            raise ConfigError(f"{path}:{lineno}: column {fcol[0]} must be > 0, got {fv!r}")
        w = 2 * math.pi / fv if fcol[0] == "period_s" else fv * _FREQ_COLS[fcol[0]]
        amp = vals[acol[0]]
        if amp < 0:
            raise ConfigError(f"{path}:{lineno}: column {acol[0]} must be >= 0, got {amp!r}")
        if acol[0] == "amplitude_deg_per_m" and dof in ROTATIONS:
            amp = math.radians(amp)
        if amp > MAX_RAO_AMPLITUDE:
            raise ConfigError(f"{path}:{lineno}: column {acol[0]} is implausibly large ({vals[acol[0]]:g}; at most "
                              f"{MAX_RAO_AMPLITUDE:g} m/m or rad/m)")
        ph = vals[pcol[0]] * _PHASE_COLS[pcol[0]]
        spd = vals.get("speed_m_s", 0.0)
        if spd < 0:
            raise ConfigError(f"{path}:{lineno}: column speed_m_s must be >= 0, got {spd!r}")
        hd = math.radians(vals["heading_deg"]) % (2 * math.pi)
        key = round(hd, 12)
        first = raw_heading.setdefault((spd, dof, key), (vals["heading_deg"], lineno))
        if first[0] != vals["heading_deg"]:
            raise ConfigError(f"{path}:{lineno}: heading {vals['heading_deg']:g} deg is the same direction as "
                              f"{first[0]:g} deg on line {first[1]} (headings are periodic); give one of them")
        data.setdefault(spd, {}).setdefault(dof, {}).setdefault(key, []).append((w, amp * np.exp(1j * ph), lineno))
    omega_ref = None
    headings = None
    per_speed = {}
    for spd in sorted(data):
        values = per_speed[spd] = {}
        at = f" at speed {spd:g} m/s" if has_speed else ""
        for dof, byh in data[spd].items():
            hs = sorted(byh)
            if headings is None:
                headings = hs
            elif hs != headings:
                raise ConfigError(f"{path}: dof {dof}{at} has headings {np.degrees(hs).round(3).tolist()} deg, "
                                  f"others have {np.degrees(headings).round(3).tolist()} deg")
            mat = []
            for h in hs:
                pts = byh[h]
                ws = np.array([p[0] for p in pts])
                if fcol[0] == "period_s":
                    order = np.argsort(ws)
                    pts = [pts[i] for i in order]
                    ws = ws[order]
                bad = np.nonzero(np.diff(ws) <= 0)[0]
                if bad.size:
                    ln = pts[bad[0] + 1][2]
                    raise ConfigError(f"{path}:{ln}: frequencies of dof {dof}{at}, heading {math.degrees(h):g} deg "
                                      f"are not strictly increasing ({ws[bad[0]]:g} then {ws[bad[0] + 1]:g} rad/s)")
                if omega_ref is None:
                    omega_ref = ws
                elif ws.shape != omega_ref.shape or not np.allclose(ws, omega_ref, rtol=1e-9):
                    raise ConfigError(f"{path}: dof {dof}{at}, heading {math.degrees(h):g} deg has a different "
                                      "frequency grid from the first block; every (dof, heading) needs the same "
                                      "frequencies")
                mat.append([p[1] for p in pts])
            values[dof] = np.array(mat, dtype=complex)
    if not per_speed:
        raise ConfigError(f"{path}: RAO table has no data rows")
    if not has_speed:
        return TableRAO(np.asarray(omega_ref), np.asarray(headings), per_speed[0.0], source=str(path))
    speeds = sorted(per_speed)
    dofs = sorted(per_speed[speeds[0]])
    for spd in speeds:
        if sorted(per_speed[spd]) != dofs:
            raise ConfigError(f"{path}: speed {spd:g} m/s has dofs {sorted(per_speed[spd])}, speed "
                              f"{speeds[0]:g} m/s has {dofs}; every speed needs the same dofs")
    values = {d: np.stack([per_speed[spd][d] for spd in speeds]) for d in dofs}
    return TableRAO(np.asarray(omega_ref), np.asarray(headings), values, source=str(path),
                    speed=np.asarray(speeds, dtype=float))


def _load_fast(path, head, body, fcol, acol, pcol, has_speed):
    """The vectorised reader of :func:`load_rao_table` (``body``: the data lines, unparsed): the same TableRAO for
    a well-formed table of plain comma-separated fields, or None for anything unusual (quotes, a short or long
    row, a field that is not a number; the row-by-row reader then finds and names the problem)."""
    n = len(head)
    if not body or any('"' in r or r.count(",") != n - 1 for r in body):
        return None
    idx = {c: head.index(c) for c in head}
    names = ((fcol, "heading_deg", acol, pcol) + (("speed_m_s",) if has_speed else ()))
    use = sorted(idx[c] for c in names)
    try:
        arr = np.loadtxt(body, delimiter=",", usecols=use, dtype=float, ndmin=2, comments=None)
    except ValueError:
        return None
    col = {c: arr[:, use.index(idx[c])] for c in names}
    if not all(np.all(np.isfinite(v)) for v in col.values()):
        return None
    k = idx["dof"]
    dof_names = [r.split(",", k + 1)[k].strip().lower() for r in body]
    order = list(dict.fromkeys(dof_names))  # first appearance, as the row reader's dict
    if any(d not in DOFS for d in order):
        return None
    rank = {d: i for i, d in enumerate(order)}
    dofi = np.array([rank[d] for d in dof_names])
    f = col[fcol]
    amp = col[acol].copy()
    sp = col["speed_m_s"] if has_speed else np.zeros(len(body))
    if np.any(f <= 0) or np.any(amp < 0) or np.any(sp < 0):
        return None
    w = 2 * math.pi / f if fcol == "period_s" else f * _FREQ_COLS[fcol]
    if acol == "amplitude_deg_per_m":
        rot = np.isin(np.array(dof_names), ROTATIONS)
        amp[rot] = np.radians(amp[rot])
    if np.any(amp > MAX_RAO_AMPLITUDE):
        return None
    c = amp * np.exp(1j * col[pcol] * _PHASE_COLS[pcol])
    raw = col["heading_deg"]
    key = np.round(np.radians(raw) % (2 * math.pi), 12)
    srt = np.lexsort((np.arange(len(body)), key, dofi, sp))  # stable: file order inside a group
    sp_s, d_s, k_s, raw_s = sp[srt], dofi[srt], key[srt], raw[srt]
    ns, nd, nh = np.unique(sp).size, len(order), np.unique(key).size
    if len(body) % (ns * nd * nh):
        return None
    nw = len(body) // (ns * nd * nh)
    shape = (ns, nd, nh, nw)
    S, D, K, RAW = (a.reshape(shape) for a in (sp_s, d_s, k_s, raw_s))
    # every (speed, dof, heading) group has nw rows, the same headings, and one raw heading per direction
    if (np.any(S != S[:, :1, :1, :1]) or np.any(D != D[:, :, :1, :1]) or np.any(K != K[..., :1])
            or np.any(K != K[:1, :1]) or np.any(RAW != RAW[..., :1])):
        return None
    W, C = w[srt].reshape(shape), c[srt].reshape(shape)
    if fcol == "period_s":
        o = np.argsort(W, axis=-1, kind="stable")
        W, C = np.take_along_axis(W, o, -1), np.take_along_axis(C, o, -1)
    w0 = W[0, 0, 0]
    if np.any(np.diff(W, axis=-1) <= 0) or not np.allclose(W, w0, rtol=1e-9, atol=0.0):
        return None
    headings = K[0, 0, :, 0]
    if not has_speed:
        return TableRAO(np.asarray(w0), np.asarray(headings), {d: C[0, i] for i, d in enumerate(order)},
                        source=str(path))
    speeds = S[:, 0, 0, 0]
    return TableRAO(np.asarray(w0), np.asarray(headings), {d: C[:, i] for d, i in sorted(rank.items())},
                    source=str(path), speed=np.asarray(speeds, dtype=float))
