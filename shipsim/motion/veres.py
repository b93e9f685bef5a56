"""A reader of ShipX / VERES ``.re1`` motion transfer functions (RAOs), for validating shipsim's BEM against them.

Format (``../shared/data/s175/PROVENANCE.md``; MSS HYDRO/utils/readdata/read_veres_TF.m): six header lines; a line
``rho g``; ``Lpp B T``; ``LCG VCG``; ``nvel nhead nfreq ndof``; then for each speed a line ``U[m/s] sinkage trim
xmtn zmtn``, for each heading a line ``beta[deg]``, for each frequency a line ``omega[rad/s]`` followed by ndof lines
``dof Re Im``. VERES axes: x aft, y starboard, z up; beta = 0 head seas; exp(+j omega t); rotations in rad per metre
of wave amplitude, at the motion reference point (xmtn, 0, zmtn). numpy only.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np


@dataclass(frozen=True)
class VeresRAO:
    """VERES transfer functions. ``speeds`` [m/s] [Ns]; ``headings_deg`` [Nh] (VERES beta, 0 = head seas);
    ``omega`` [rad/s] [Nw]; ``values`` complex [Ns, Nh, Nw, ndof] (dofs 1..6: surge, sway, heave [m/m], roll,
    pitch, yaw [rad/m], VERES axes); ``rho`` [kg/m^3], ``g`` [m/s^2], ``lpp``, ``beam``, ``draught``, ``lcg``,
    ``vcg`` [m] as the file states them."""

    speeds: np.ndarray
    headings_deg: np.ndarray
    omega: np.ndarray
    values: np.ndarray
    rho: float
    g: float
    lpp: float
    beam: float
    draught: float
    lcg: float
    vcg: float

    def amplitude(self, dof, heading_deg, speed_index=0):
        """|H| [Nw] of ``dof`` (1-based VERES number, 3 heave, 5 pitch) at the heading ``heading_deg`` [deg]."""
        ih = int(np.argmin(np.abs(self.headings_deg - heading_deg)))
        if abs(self.headings_deg[ih] - heading_deg) > 1e-6:
            raise ValueError(f"heading {heading_deg:g} deg is not in the table ({self.headings_deg.tolist()})")
        return np.abs(self.values[speed_index, ih, :, dof - 1])


def read_re1(path):
    """Read a VERES ``.re1`` file (module docstring) into :class:`VeresRAO`. ValueError naming the file on a
    malformed one."""
    path = Path(path)
    try:
        tokens = path.read_text(encoding="ascii").splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path}: cannot read the VERES file ({exc})") from None
    body = " ".join(tokens[6:]).split()
    pos = 0

    def take(k):
        nonlocal pos
        if pos + k > len(body):
            raise ValueError(f"{path}: ends early (a VERES .re1 file expected)")
        out = body[pos:pos + k]
        pos += k
        try:
            return [float(t) for t in out]
        except ValueError:
            raise ValueError(f"{path}: expected numbers, got {' '.join(out)!r}") from None

    rho, g = take(2)
    lpp, beam, draught = take(3)
    lcg, vcg = take(2)
    nvel, nhead, nfreq, ndof = (int(x) for x in take(4))
    speeds, heads, omega = np.zeros(nvel), np.zeros(nhead), np.zeros(nfreq)
    vals = np.zeros((nvel, nhead, nfreq, ndof), complex)
    for iv in range(nvel):
        speeds[iv] = take(5)[0]
        for ih in range(nhead):
            heads[ih] = take(1)[0]
            for iw in range(nfreq):
                omega[iw] = take(1)[0]
                for _ in range(ndof):
                    d, re, im = take(3)
                    vals[iv, ih, iw, int(d) - 1] = complex(re, im)
    return VeresRAO(speeds, heads, omega, vals, rho, g, lpp, beam, draught, lcg, vcg)
