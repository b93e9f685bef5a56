"""Hull offsets: a reader of ShipX MGF half-breadth sections and the closed triangle mesh lofted through them.

ShipX (VERES) ``.mgf`` geometry, as read from the S-175 file of ``../shared/data/s175/PROVENANCE.md``: a name
line, three blank lines, Lpp [m], then to the end of the file for each section a line with its number, a line
with its x [m], a line with its number of points n and n lines ``half-breadth_m  height_above_baseline_m`` from
the deck down to the keel (the last point on the centre line). ShipX axes: **x aft**, origin at Lpp/2; half
sections (the other side is the mirror image).

:func:`mgf_hull` turns them into a closed, outward-oriented triangle mesh in shipsim's body frame
(docs/conventions.md: x forward, y port, z up, origin midships on the centre line at the calm waterline): body
x = -x_ShipX, body z = height above base - draught. Each section's polyline is resampled at equal steps of its
girth (deck edge to keel, ``girth_points`` points), neighbouring sections are joined point to point by two
triangles per quad (a ruled surface between stations, as a trapezoidal rule in x), the deck is closed by the strip
between the two deck edges, and the end sections (forward perpendicular, transom) by strips of mirror-symmetric,
hence convex, trapezoids. numpy only.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np


@dataclass(frozen=True)
class MgfSection:
    """One half-breadth section: ``number``, ``x`` [m] (ShipX axes: aft of Lpp/2), ``half_breadth`` [m] [n] and
    ``height`` [m] above the baseline [n], from the deck down to the keel."""

    number: int
    x: float
    half_breadth: np.ndarray
    height: np.ndarray


@dataclass(frozen=True)
class MgfHull:
    """A ShipX MGF file: ``name``, ``lpp`` [m], ``sections`` ordered as in the file (bow first for S-175)."""

    name: str
    lpp: float
    sections: tuple


def read_mgf(path):
    """Read a ShipX ``.mgf`` half-breadth file (module docstring). ValueError naming the file and the line on a
    malformed file."""
    path = Path(path)
    try:
        lines = [ln.strip() for ln in path.read_text(encoding="utf-8", errors="strict").splitlines()]
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path}: cannot read the MGF file ({exc})") from None
    i = 0

    def take(kind, what):
        nonlocal i
        while i < len(lines) and not lines[i]:
            i += 1
        if i >= len(lines):
            raise ValueError(f"{path}: ends before {what}")
        text = lines[i]
        i += 1
        try:
            return [kind(t) for t in text.split()]
        except ValueError:
            raise ValueError(f"{path}: line {i}: expected {what}, got {text!r}") from None

    if not lines:
        raise ValueError(f"{path}: empty MGF file")
    name = lines[0]
    i = 1
    lpp = take(float, "Lpp [m]")[0]
    sections = []
    while any(lines[i:]):
        num = take(int, "a section number")[0]
        x = take(float, "the section's x [m]")[0]
        n = take(int, "the section's number of points")[0]
        if n < 2:
            raise ValueError(f"{path}: section {num} has {n} points; at least 2 are needed")
        pts = np.array([take(float, f"'half-breadth height' of section {num}") for _ in range(n)], float)
        if pts.shape != (n, 2) or not np.all(np.isfinite(pts)) or np.any(pts[:, 0] < 0):
            raise ValueError(f"{path}: section {num}: points must be two finite numbers, half-breadth >= 0")
        sections.append(MgfSection(num, x, pts[:, 0].copy(), pts[:, 1].copy()))
    if len(sections) < 2:
        raise ValueError(f"{path}: {len(sections)} sections; a hull needs at least 2")
    xs = np.array([s.x for s in sections])
    if not (np.all(np.diff(xs) > 0) or np.all(np.diff(xs) < 0)):
        raise ValueError(f"{path}: section x values must be strictly monotonic")
    return MgfHull(name, float(lpp), tuple(sections))


def _resample(section, n):
    """(y, z) [n] at equal girth steps of a section's polyline (deck to keel)."""
    y, z = section.half_breadth, section.height
    s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(y), np.diff(z)))])
    if s[-1] <= 0:
        raise ValueError(f"section {section.number}: zero girth")
    sg = np.linspace(0.0, s[-1], n)
    ys, zs = np.interp(sg, s, y), np.interp(sg, s, z)
    ys[-1] = 0.0  # the keel point on the centre line (every ShipX section ends there)
    return ys, zs


def mgf_hull(source, draught, *, girth_points=17):
    """Closed triangle mesh (vertices [V, 3] [m], faces [F, 3], outward normals) of a ShipX MGF hull in the body
    frame, floating at the even-keel ``draught`` [m] (body z = height above base - draught).

    ``source``: an :class:`MgfHull` or a path to a ``.mgf`` file; ``girth_points``: points per half section
    (deck edge to keel) after resampling. Each section must end on the centre line (half-breadth 0)."""
    hull = source if isinstance(source, MgfHull) else read_mgf(source)
    n = int(girth_points)
    if n < 3:
        raise ValueError(f"girth_points: must be >= 3, got {girth_points!r}")
    secs = sorted(hull.sections, key=lambda s: -s.x)  # body x ascending (stern first)
    for s in secs:
        if s.half_breadth[-1] > 1e-9:
            raise ValueError(f"section {s.number}: the last point must be on the centre line (half-breadth 0)")
    rings = []
    for s in secs:
        y, z = _resample(s, n)
        x = np.full(n, -s.x)
        port = np.stack([x, y, z - draught], axis=1)  # deck edge (0) -> keel (n-1)
        stbd = port[-2::-1] * np.array([1.0, -1.0, 1.0])  # keel side -> starboard deck edge
        rings.append(np.concatenate([port, stbd]))  # 2n - 1 points, closed by the deck edge-to-edge line
    m = 2 * n - 1
    v = np.concatenate(rings)
    faces = []
    for i in range(len(rings) - 1):  # sides, bottom and deck between stations i (aft) and i + 1 (forward)
        a0, b0 = i * m, (i + 1) * m
        for j in range(m):
            k = (j + 1) % m
            faces += [[a0 + j, b0 + j, b0 + k], [a0 + j, b0 + k, a0 + k]]
    for r, flip in ((0, True), (len(rings) - 1, False)):  # end caps: strips of mirror-symmetric trapezoids
        o = r * m
        for j in range(n - 1):
            pj, pk = o + j, o + j + 1
            sj, sk = o + m - 1 - j, o + m - 2 - j
            tris = [[pj, sj, sk], [pj, sk, pk]] if j < n - 2 else [[pj, sj, pk]]
            faces += [t[::-1] if flip else t for t in tris]
    f = np.asarray(faces, np.int64)
    p = v[f]
    area2 = np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
    f = f[area2 > 1e-12]  # degenerate triangles (where a half-breadth is 0 on both stations)
    p = v[f]
    vol = np.sum(np.einsum("fi,fi->f", p[:, 0], np.cross(p[:, 1], p[:, 2]))) / 6.0
    if vol < 0:
        f = f[:, [0, 2, 1]]
    return v, f
