"""Point-scatterer models of a ship in the body frame (x forward, y port, z up; origin midships at the waterline).

The default is a scatterer model of the LCU 1610 landing craft (:data:`shipsim.motion.rao.LCU_1610`): hull sheer
line and wing walls, transom, bow ramp (top edge and hinge), well-deck fittings, the starboard-aft pilothouse and its
mast. Dimensions follow the main particulars (LOA 41.1 m, beam 8.8 m); heights are drawing-level estimates
(wing-wall top 2.8 m, pilothouse roof 6.5 m, mast top 12 m above the waterline). The RCS per point [m^2] is a
coarse engineering value by feature type (plates and corners stronger than edges); see docs/ship-model.md.
"""

from __future__ import annotations

import csv
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ConfigError, short_repr


def aspect_factor_numpy(s, R, points, v_in, v_out, index):
    """The numpy twin of :meth:`ScattererSet.aspect_factor` (``points`` gathered [P, K, 3]), which tests it:
    sqrt(sigma / rcs) = (c_in c_out)^(p / 4), c = max(0, n_e . u_hat) for each leg [P, K]."""
    n_e = np.einsum("pij,kj->pki", R, s.normals[index])
    ui = np.asarray(v_in, float) - points
    uo = np.asarray(v_out, float) - points
    ci = np.maximum(np.einsum("pki,pki->pk", n_e, ui) / np.linalg.norm(ui, axis=-1), 0.0)
    co = np.maximum(np.einsum("pki,pki->pk", n_e, uo) / np.linalg.norm(uo, axis=-1), 0.0)
    p = s.lobe_exponent[index][None, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(p > 0, (ci * co) ** (p / 4.0), 1.0)


class SubmergedScatterersWarning(UserWarning):
    """Some scatterers of a loaded or sampled set lie below the calm waterline (body z < 0)."""


def warn_submerged(s, stacklevel=3):
    """Warn (:class:`SubmergedScatterersWarning`, one line) when points of the :class:`ScattererSet` ``s`` lie
    below the calm waterline (body z < 0 [m]): the backends give a point below the sea surface no return, so such
    points are silent while submerged. Returns the number of such points."""
    n = int(np.count_nonzero(s.positions[:, 2] < 0.0))
    if n:
        warnings.warn(f"{s.source or 'scatterers'}: {n} of {len(s)} scatterers are below the waterline "
                      "(body z < 0 m); they return nothing while submerged", SubmergedScatterersWarning,
                      stacklevel=stacklevel)
    return n


#: largest RCS of one point [m^2] (70 dBsm: a whole large ship is 40-60 dBsm): a value above it is a units error,
#: and 1e300 made the echo amplitudes overflow to NaN
MAX_POINT_RCS_M2 = 1.0e7
#: largest body-frame coordinate of a point [m] (a ship is at most ~500 m long)
MAX_POINT_OFFSET_M = 1.0e4


@dataclass(frozen=True)
class ScattererSet:
    """Point scatterers. ``positions`` [m] shape [N, 3] in the body frame, ``rcs`` [m^2] shape [N],
    ``labels`` the N feature names (a tuple).

    Optional aspect-dependent RCS: ``normals`` [N, 3] (body frame) and ``lobe_exponent`` [N] p >= 0 give
    sigma = rcs (max(0, n.u_in) max(0, n.u_out))^(p/2), u_in/u_out the unit vectors from the point towards where
    its incident wave comes from and where its scattered wave goes (both the radar for a direct monostatic path:
    sigma = rcs cos^p theta). p = 0, or no normals, is isotropic.

    Frozen, its arrays read-only copies (the plan carries one, and a stage cannot change what the next reads):
    a changed set is a new one (``dataclasses.replace``).
    """

    positions: np.ndarray
    rcs: np.ndarray
    labels: tuple[str, ...] = ()
    source: str = ""
    normals: np.ndarray | None = None
    lobe_exponent: np.ndarray | None = None

    def __post_init__(self):
        set_ = object.__setattr__  # frozen: the checked, normalised values are set once, here
        set_(self, "positions", np.array(self.positions, dtype=float).reshape(-1, 3))
        set_(self, "rcs", np.array(self.rcs, dtype=float).reshape(-1))
        if self.rcs.size != self.positions.shape[0]:
            raise ConfigError(f"{self.source or 'scatterers'}: {self.positions.shape[0]} positions but "
                              f"{self.rcs.size} RCS values")
        if self.positions.shape[0] == 0:
            raise ConfigError(f"{self.source or 'scatterers'}: the scatterer set is empty")
        if not np.all(np.isfinite(self.positions)) or not np.all(np.isfinite(self.rcs)):
            raise ConfigError(f"{self.source or 'scatterers'}: positions and RCS must be finite")
        if np.any(self.rcs < 0):
            raise ConfigError(f"{self.source or 'scatterers'}: RCS must be >= 0 m^2, got min {self.rcs.min()!r}")
        if np.any(self.rcs > MAX_POINT_RCS_M2):
            i = int(np.argmax(self.rcs))
            raise ConfigError(f"{self.source or 'scatterers'}: point {i} ({self.labels[i] if self.labels else 'point'})"
                              f": RCS must be <= {MAX_POINT_RCS_M2:g} m^2 (70 dBsm, above any ship's), got "
                              f"{self.rcs[i]!r}")
        far = np.abs(self.positions).max()
        if far > MAX_POINT_OFFSET_M:
            raise ConfigError(f"{self.source or 'scatterers'}: positions must be within {MAX_POINT_OFFSET_M:g} m of "
                              f"the ship's reference point (body frame), got a coordinate {far!r}")
        set_(self, "labels", tuple(self.labels) if self.labels else ("point",) * self.rcs.size)
        if self.normals is not None:
            n = np.asarray(self.normals, dtype=float).reshape(-1, 3)
            norm = np.linalg.norm(n, axis=1)
            if n.shape[0] != self.rcs.size or np.any(~np.isfinite(norm)) or np.any(norm == 0):
                raise ConfigError(f"{self.source or 'scatterers'}: normals must be {self.rcs.size} non-zero vectors")
            set_(self, "normals", n / norm[:, None])
            lobe = np.zeros(self.rcs.size) if self.lobe_exponent is None else np.asarray(self.lobe_exponent, float)
            if lobe.shape != (self.rcs.size,) or np.any(~np.isfinite(lobe)) or np.any(lobe < 0):
                raise ConfigError(f"{self.source or 'scatterers'}: lobe_exponent must be >= 0 for every point")
            set_(self, "lobe_exponent", np.array(lobe, dtype=float))
        elif self.lobe_exponent is not None:  # no normals: isotropic, the exponents kept as given (a copy)
            set_(self, "lobe_exponent", np.array(self.lobe_exponent, dtype=float))
        for name in ("positions", "rcs", "normals", "lobe_exponent"):
            a = getattr(self, name)
            if a is not None:
                a.setflags(write=False)

    @property
    def aspect_dependent(self):
        """True when any point has a lobe (normals given and exponent > 0)."""
        return self.normals is not None and bool(np.any(self.lobe_exponent > 0))

    def aspect_factor(self, R, points, v_in, v_out, index, columns=None):
        """Amplitude factor sqrt(sigma / rcs) [P, K] of paths whose column k scatters on point ``index[k]``:
        ``R`` body-to-earth rotations [P, 3, 3]; ``points`` earth positions [P, K, 3], or with ``columns`` [K]
        the points of every pulse [P, M, 3] of which column k uses ``points[:, columns[k]]`` (no gathered copy);
        ``v_in``, ``v_out`` the (virtual) sources of the two legs [m], broadcastable to [P, K, 3]. None when
        every point is isotropic. A numba kernel (:func:`shipsim.ship._aspect.aspect_kernel`, one pass, no
        temporaries) with the numpy twin :func:`aspect_factor_numpy`."""
        if not self.aspect_dependent:
            return None
        from ._aspect import aspect_kernel

        R = np.ascontiguousarray(R, float)
        pts = np.asarray(points, float)
        index = np.ascontiguousarray(index, np.int64)
        cols = np.arange(index.size) if columns is None else np.ascontiguousarray(columns, np.int64)
        shape = (pts.shape[0], index.size, 3)
        mono = v_out is v_in
        vi = np.broadcast_to(np.asarray(v_in, float), shape)
        vo = vi if mono else np.broadcast_to(np.asarray(v_out, float), shape)
        out = np.empty(shape[:2])
        return aspect_kernel(R, pts, cols, index, vi, vo, self.normals, self.lobe_exponent, mono, out)

    def __len__(self):
        return self.rcs.size

    def subset(self, idx):
        idx = np.atleast_1d(idx)
        return ScattererSet(self.positions[idx], self.rcs[idx], [self.labels[i] for i in idx], self.source,
                            None if self.normals is None else self.normals[idx],
                            None if self.lobe_exponent is None else self.lobe_exponent[idx])


def landing_craft_scatterers(length_overall=41.1, beam=8.8):
    """The default LCU 1610 scatterer set (100 points). Lengths [m]; see the module docstring."""
    pts, rcs, lab = [], [], []

    def add(p, s, name):
        pts.append(p)
        rcs.append(s)
        lab.append(name)

    half_l = length_overall / 2 - 1.0  # hull at the waterline; the ramp overhangs the bow by ~1 m
    hb = beam / 2
    for x in np.linspace(-half_l, half_l, 20):  # wing-wall tops / sheer line, both sides
        add((x, hb, 2.8), 1.0, "sheer_port")
        add((x, -hb, 2.8), 1.0, "sheer_stbd")
    for x in (-half_l, half_l):  # hull corners at the chine
        for y in (hb, -hb):
            add((x, y, 0.5), 5.0, "hull_corner")
    for y in np.linspace(-hb, hb, 9):  # transom edge
        add((-half_l, y, 2.0), 2.0, "transom")
    for y in np.linspace(-3.0, 3.0, 7):  # bow ramp: raised top edge and hinge
        add((half_l + 1.0, y, 3.5), 10.0, "ramp_top")
        add((half_l, y, 1.2), 3.0, "ramp_hinge")
    for x in np.linspace(-8.0, 14.0, 6):  # well-deck fittings (bollards, cargo tie-downs)
        for y in (-2.5, 0.0, 2.5):
            add((x, y, 1.0), 0.5, "well_deck")
    for x in (-18.0, -12.0):  # pilothouse, aft, offset to starboard
        for y in (-4.2, -1.0):
            for z in (2.8, 6.5):
                add((x, y, z), 3.0, "pilothouse")
    for z in np.linspace(7.4, 11.0, 6):
        add((-15.0, -2.6, z), 0.5, "mast")
    add((-15.0, -2.6, 12.0), 1.0, "mast_top")
    return ScattererSet(np.array(pts), np.array(rcs), lab, source="LCU 1610 built-in")


def load_scatterers(path, num_points=None, rcs_total=None, seed=0):
    """Load a scatterer set from YAML, CSV, PLY or OBJ.

    * YAML: ``scatterers: [{x_m, y_m, z_m, rcs_m2, label?}, ...]``
    * CSV: header ``x_m,y_m,z_m,rcs_m2[,label]``
    * PLY / OBJ triangle mesh: sampled with :func:`sample_mesh` (``num_points``, default 100).
    Errors name the file and line. Points below the waterline (body z < 0) emit a
    :class:`SubmergedScatterersWarning` (see :func:`warn_submerged`).
    """
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: scatterer file not found")
    try:
        s = _load(path, num_points, rcs_total, seed)
    except UnicodeDecodeError:
        raise ConfigError(f"{path}: not a text file in UTF-8") from None
    warn_submerged(s)
    return s


def _load(path, num_points, rcs_total, seed):
    suf = path.suffix.lower()
    if suf in (".yaml", ".yml"):
        from ..yamlio import read_yaml

        doc = read_yaml(path, "scatterer file")  # duplicate keys, alias bombs, deep nesting refused
        items = doc.get("scatterers") if isinstance(doc, dict) else None
        if not isinstance(items, list):
            raise ConfigError(f"{path}: expected a top-level 'scatterers' list")
        pts, rcs, lab, nrm, lobe = [], [], [], [], []
        for i, it in enumerate(items):
            try:
                pts.append((float(it["x_m"]), float(it["y_m"]), float(it["z_m"])))
                rcs.append(float(it["rcs_m2"]))
                nrm.append((float(it.get("nx", 0)), float(it.get("ny", 0)), float(it.get("nz", 1))))
                lobe.append(float(it.get("lobe_exponent", 0)))
            except (KeyError, TypeError, ValueError, AttributeError):
                raise ConfigError(f"{path}: scatterers[{i}] needs numeric x_m, y_m, z_m, rcs_m2, got "
                                  f"{short_repr(it)}") from None
            lab.append(str(it.get("label", "point")))
        has = any(("lobe_exponent" in it) for it in items)
        for i, it in enumerate(items):
            if any(k in it for k in ("nx", "ny", "nz")) and "lobe_exponent" not in it:
                raise ConfigError(f"{path}: scatterers[{i}] gives a normal without lobe_exponent")
        return ScattererSet(np.array(pts), np.array(rcs), lab, str(path), np.array(nrm) if has else None,
                            np.array(lobe) if has else None)
    if suf == ".csv":
        with path.open(newline="", encoding="utf-8-sig") as fh:  # a spreadsheet's byte-order mark is accepted
            rows = [r for r in csv.reader(fh) if r and not r[0].lstrip().startswith("#")]
        head = [h.strip() for h in rows[0]] if rows else []
        dup = sorted({h for h in head if head.count(h) > 1})
        if dup:
            raise ConfigError(f"{path}:1: duplicated column {dup[0]!r} in header {head}")
        for c in ("x_m", "y_m", "z_m", "rcs_m2"):
            if c not in head:
                raise ConfigError(f"{path}: missing column '{c}' in header {head}")
        has = "lobe_exponent" in head
        if not has and any(c in head for c in ("nx", "ny", "nz")):
            raise ConfigError(f"{path}: columns nx, ny, nz need a lobe_exponent column")
        if has:
            for c in ("nx", "ny", "nz"):
                if c not in head:
                    raise ConfigError(f"{path}: column lobe_exponent needs columns nx, ny, nz; missing '{c}'")
        pts, rcs, lab, nrm, lobe = [], [], [], [], []
        for ln, r in enumerate(rows[1:], start=2):
            try:
                pts.append(tuple(float(r[head.index(c)]) for c in ("x_m", "y_m", "z_m")))
                rcs.append(float(r[head.index("rcs_m2")]))
                if has:
                    nrm.append(tuple(float(r[head.index(c)]) for c in ("nx", "ny", "nz")))
                    lobe.append(float(r[head.index("lobe_exponent")]))
            except (ValueError, IndexError):
                raise ConfigError(f"{path}:{ln}: expected numbers for x_m, y_m, z_m, rcs_m2, got {r!r}") from None
            lab.append(r[head.index("label")] if "label" in head else "point")
        return ScattererSet(np.array(pts), np.array(rcs), lab, str(path), np.array(nrm) if has else None,
                            np.array(lobe) if has else None)
    if suf in (".ply", ".obj"):
        from .mesh import read_mesh
        v, f = read_mesh(path)
        return _sample_mesh(v, f, num_points or 100, rcs_total, seed, str(path))
    raise ConfigError(f"{path}: unknown scatterer file type {suf!r} (expected .yaml, .csv, .ply or .obj)")


def sample_mesh(vertices, faces, num_points=100, rcs_total=None, seed=0, source="mesh"):
    """Sample ``num_points`` scatterers on a triangle mesh, area-weighted and seeded.

    ``vertices`` [V, 3] [m], ``faces`` [F, 3] int. Each point gets RCS = rcs_total / num_points [m^2]
    (default: the mesh's total area / num_points, a crude 'unit reflectivity per square metre').
    Points below the waterline (body z < 0) emit a :class:`SubmergedScatterersWarning`.
    """
    out = _sample_mesh(vertices, faces, num_points, rcs_total, seed, source)
    warn_submerged(out)
    return out


def _sample_mesh(vertices, faces, num_points, rcs_total, seed, source):
    v = np.asarray(vertices, dtype=float)
    f = np.asarray(faces, dtype=int)
    if num_points < 1:
        raise ConfigError(f"ship.num_points: must be >= 1, got {num_points!r}")
    a = 0.5 * np.linalg.norm(np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]), axis=1)
    if a.sum() <= 0:
        raise ConfigError(f"{source}: mesh has zero area")
    rng = np.random.default_rng(seed)
    tri = rng.choice(len(f), size=num_points, p=a / a.sum())
    r1, r2 = rng.random(num_points), rng.random(num_points)
    s = np.sqrt(r1)
    p = ((1 - s)[:, None] * v[f[tri, 0]] + (s * (1 - r2))[:, None] * v[f[tri, 1]]
         + (s * r2)[:, None] * v[f[tri, 2]])
    tot = a.sum() if rcs_total is None else float(rcs_total)
    return ScattererSet(p, np.full(num_points, tot / num_points), ["mesh"] * num_points, source=source)
