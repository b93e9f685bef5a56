"""The ship model: one hull, from which every other model of a run is derived.

A :class:`HullModel` is a closed triangle mesh of the whole ship (hull, bulwarks, ramps, deckhouse, mast) placed
at its hydrostatic equilibrium in the body frame (x forward from midships, y to port, z up from the calm
waterline; docs/conventions.md), with its loading: mass, centre of gravity and radii of gyration from a weight
estimate. From it come

* the surface of the ``po`` backend and the Sionna scene's target (:meth:`HullModel.mesh`, written as PLY);
* the wetted hull and the mass matrix of the BEM RAOs (:meth:`HullModel.bem_inputs`);
* the hydrostatics (:attr:`HullModel.hydro`: volume, KB, BM, GM from the hull itself, never assumed) and the
  closed-form particulars (:meth:`HullModel.particulars`: waterline length, beam, mean draught, C_B, GM);
* the point scatterers (:func:`shipsim.ship.points.hull_points`: derived from the mesh's plates, edges and
  corners, with aspect-averaged RCS values tied to physical optics).

Builders (``ship.hull`` in a scenario): :func:`lcu1610` (the LCU 1610 as built, the default; ``loading`` full or
light), :func:`box_hull` (the box of shipsim <= 0.x, kept as a named test hull), :func:`wigley`, :func:`s175`
(from its published offsets, read from the shared data folder), :func:`parametric` (a ship from its particulars)
and :func:`from_mesh` (a PLY/OBJ file already in the body frame). Every number of the LCU is cited in
:data:`LCU_SOURCES` or marked as an estimate (docs/ship-model.md lists them).

The equilibrium (:func:`float_hull`): the waterline plane z = T_mid - t x of the construction frame (z up from the
baseline) for which rho V = mass and the centre of buoyancy lies on the vertical through G (x_B = x_G in the body
frame), solved by Newton's method on the exact polyhedral hydrostatics; drafts are read at the perpendiculars.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..constants import G, RHO_SEAWATER
from ..errors import ConfigError

FT = 0.3048  #: one foot [m]
LONG_TON = 1016.0469088  #: one long ton [kg]

#: where the LCU 1610's published numbers come from (keys used in :data:`LCU_PARTICULARS`)
LCU_SOURCES = {
    "fact_file": "US Navy fact file, 'Landing Craft, Mechanized and Utility - LCM/LCU', General Characteristics, "
                 "LCU 1610 class (Naval Sea Systems Command): length 134 ft 9 in (41.1 m), beam 29 ft, "
                 "displacement 200 LT (203.21 t) light and 375 LT (381.02 t) full load, 2 Detroit 12V-71 diesels, "
                 "twin shafts in Kort nozzles, 11 kn, range 1200 nm at 8 kn, crew 14, capacity 170 LT; "
                 "https://www.navy.mil/NAVYDATA/fact_display.asp?cid=4200&tid=1600&ct=4",
    "uct": "'LCU1610 Class Operations Platform - Geometry and Hydrostatics' (US Navy underwater construction "
           "handbook; text reproduced at https://www.scubadivingchicago.us/underwater-construction/"
           "lcu1610-class-operations-platform.html): length between perpendiculars 134 ft, beam 29 ft, depth to "
           "the vehicle deck amidships 8 ft, bulwark to 12.5 ft, landing displacement 374 LT with drafts 3.92 ft "
           "forward and 7.13 ft aft, bow ramp and stern gate (drive-through), house structure on the starboard "
           "side only, top of the mast 34.13 ft and the radar atop the pilot house 20.63 ft above the design "
           "waterline, all-welded steel, frames 1.75 ft, 14 transverse bulkheads",
}

#: the LCU 1610's particulars: (value in SI, source key or 'estimate: why')
LCU_PARTICULARS = {
    "loa_m": (41.1, "fact_file"),
    "lbp_m": (134 * FT, "uct"),  # 40.84 m
    "beam_m": (29 * FT, "uct"),  # 8.84 m (fact file: 29 ft)
    "depth_m": (8 * FT, "uct"),  # 2.44 m, baseline to the vehicle deck
    "bulwark_top_m": (12.5 * FT, "uct"),  # 3.81 m above the baseline
    "draft_fwd_m": (3.92 * FT, "uct"),  # 1.19 m
    "draft_aft_m": (7.13 * FT, "uct"),  # 2.17 m
    "radar_above_wl_m": (20.63 * FT, "uct"),  # 6.29 m
    "mast_above_wl_m": (34.13 * FT, "uct"),  # 10.40 m
    "full_load_kg": (375 * LONG_TON, "fact_file"),  # 381.02 t
    "light_kg": (200 * LONG_TON, "fact_file"),  # 203.21 t
    # estimates (not published): the underwater end forms and the superstructure's plan dimensions
    "bow_rake_m": (12.0, "estimate: length of the raked forefoot, bottom knuckle to the ramp hinge at the deck"),
    "transom_bottom_m": (1.80, "estimate: height of the transom's lower edge above the baseline, over the "
                               "propeller tunnels"),
    "stern_run_m": (17.22, "fitted: length of the rising run aft (the tunnels), so that the hull displaces the "
                           "published 371.7 m^3 at the published drafts (tests/test_ship_model.py re-derives it)"),
    "bulwark_thickness_m": (0.60, "estimate: wing-wall width"),
    "ramp_thickness_m": (0.30, "estimate"),
    "deckhouse_x_m": ((-20.0, -9.0), "estimate: aft end and forward end of the deckhouse"),
    "deckhouse_width_m": (3.2, "estimate: from the starboard side inwards"),
    "deckhouse_top_m": (5.40, "estimate: deckhouse roof above the baseline (about 3 m above the vehicle deck)"),
    "pilothouse_x_m": ((-17.0, -12.0), "estimate"),
    "pilothouse_width_m": (2.8, "estimate"),
    "radar_size_m": (0.40, "estimate: the radar antenna housing atop the pilot house (its top is the published "
                           "radar height)"),
    "mast_x_m": (-14.5, "estimate"),
    "mast_section_m": (0.30, "estimate"),
}

#: the ramp's rake [rad] from vertical: derived from LOA - LBP (the ramp top overhangs the bow perpendicular, at
#: the ramp hinge, by LOA - LBP over the ramp's height, bulwark top less depth)
LCU_RAMP_RAKE = math.atan((LCU_PARTICULARS["loa_m"][0] - LCU_PARTICULARS["lbp_m"][0])
                          / (LCU_PARTICULARS["bulwark_top_m"][0] - LCU_PARTICULARS["depth_m"][0]))


# -- geometry -----------------------------------------------------------------------------------------------------
def box(lo, hi):
    """Closed axis-aligned box: (vertices [8, 3], faces [12, 3]), outward normals."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    v = np.array([[(hi if i & 1 else lo)[0], (hi if i & 2 else lo)[1], (hi if i & 4 else lo)[2]] for i in range(8)])
    f = np.array([[0, 2, 3], [0, 3, 1], [4, 5, 7], [4, 7, 6], [0, 1, 5], [0, 5, 4],
                  [2, 6, 7], [2, 7, 3], [0, 4, 6], [0, 6, 2], [1, 3, 7], [1, 7, 5]])
    return v, f


def prism_y(profile, y0, y1):
    """Closed prism: the convex polygon ``profile`` [(x, z), ...] (counter-clockwise seen from +y... either order)
    extruded over y0 <= y <= y1. Returns (vertices, faces) with outward normals."""
    p = np.asarray(profile, float)
    n = len(p)
    area2 = np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1])
    if area2 < 0:  # make it counter-clockwise in the (x, z) plane
        p = p[::-1]
    v = np.concatenate([np.column_stack([p[:, 0], np.full(n, y0), p[:, 1]]),
                        np.column_stack([p[:, 0], np.full(n, y1), p[:, 1]])])
    faces = []
    # (x, z) counter-clockwise: its normal is x^ cross z^ = -y^, so the y0 face keeps this order
    for k in range(1, n - 1):
        faces.append([0, k, k + 1])
        faces.append([n, n + k + 1, n + k])
    for k in range(n):
        a, b = k, (k + 1) % n
        faces.append([a, n + a, n + b])
        faces.append([a, n + b, b])
    return v, np.array(faces)


def combine(parts):
    """One (vertices, faces) of several closed parts (vertices not merged: each part stays closed)."""
    vs, fs, n = [], [], 0
    for v, f in parts:
        vs.append(np.asarray(v, float))
        fs.append(np.asarray(f, np.int64) + n)
        n += len(v)
    return np.concatenate(vs), np.concatenate(fs)


def _f32(v):
    """Vertices rounded to float32, as the PLY files hold them (so that the file and the model are one mesh)."""
    return np.asarray(v, float).astype(np.float32).astype(np.float64)


@dataclass(frozen=True)
class Part:
    """One closed piece of the ship (construction or body frame): ``name``, ``kind`` (hull, bulwark, ramp, gate,
    deckhouse, pilothouse, mast, radar, superstructure), vertices [V, 3] [m], faces [F, 3]."""

    name: str
    kind: str
    vertices: np.ndarray
    faces: np.ndarray


@dataclass(frozen=True)
class WeightItem:
    """An item of a weight estimate: ``mass`` [kg], ``centre`` (x, y, z) [m] in the construction frame (x forward
    from midships, y to port, z above the baseline), ``size`` (lx, ly, lz) [m] of the solid box it is spread over
    (its own inertia), ``note``: what it is and where the number comes from."""

    name: str
    mass: float
    centre: tuple
    size: tuple
    note: str = ""


def mass_properties(items):
    """(mass [kg], centre of gravity [3] [m], inertia about G [3, 3] [kg m^2]) of weight items (each a uniform
    solid box of its size)."""
    m = np.array([it.mass for it in items], float)
    c = np.array([it.centre for it in items], float)
    s = np.array([it.size for it in items], float)
    M = float(m.sum())
    cg = (m[:, None] * c).sum(0) / M
    d = c - cg
    own = m[:, None] * (np.stack([s[:, 1] ** 2 + s[:, 2] ** 2, s[:, 0] ** 2 + s[:, 2] ** 2,
                                  s[:, 0] ** 2 + s[:, 1] ** 2], 1) / 12.0)
    inertia = np.diag(own.sum(0))
    for mi, di in zip(m, d):
        inertia += mi * (di @ di * np.eye(3) - np.outer(di, di))
    return M, cg, inertia


def _rot_y(beta):
    c, s = math.cos(beta), math.sin(beta)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def to_body(points, t_mid, trim):
    """Construction-frame points -> body frame for the waterline z = t_mid - trim x (trim > 0: down by the
    stern): the waterline above midships becomes the origin and the waterline plane z = 0."""
    p = np.asarray(points, float) - np.array([0.0, 0.0, t_mid])
    return p @ _rot_y(-math.atan(trim)).T


def from_body(points, t_mid, trim):
    """Inverse of :func:`to_body`."""
    return np.asarray(points, float) @ _rot_y(-math.atan(trim)) + np.array([0.0, 0.0, t_mid])


def _displacement(v, f, t_mid, trim, cg, rho):
    from .hydrostatics import _tri_integrals
    from .meshops import clip_mesh

    vb = to_body(v, t_mid, trim)
    wv, wf = clip_mesh(vb, f)
    if not len(wf):
        return 0.0, np.zeros(3), to_body(cg[None, :], t_mid, trim)[0]
    it = _tri_integrals(wv, wf)
    vol = it["z"]
    cob = np.array([it["xz"], it["yz"], it["zz2"]]) / vol if vol > 0 else np.zeros(3)
    return vol, cob, to_body(cg[None, :], t_mid, trim)[0]


def float_hull(vertices, faces, mass, cg, rho=RHO_SEAWATER, guess=(1.0, 0.0), tol=1e-9):
    """The equilibrium waterline of a hull (construction frame: z above the baseline) carrying ``mass`` [kg] with
    its centre of gravity ``cg`` [m]: (t_mid [m], trim [-]) of the plane z = t_mid - trim x, with rho V = mass and
    x_B = x_G in the body frame (:func:`to_body`). Newton's method with a finite-difference Jacobian on the exact
    polyhedral volume and centre of buoyancy. Raises ValueError when the hull cannot carry the mass."""
    v, f = np.asarray(vertices, float), np.asarray(faces, np.int64)
    cg = np.asarray(cg, float)
    target = float(mass) / rho
    scale = float(np.ptp(v[:, 2]))
    length = float(np.ptp(v[:, 0]))
    x = np.array(guess, float)

    def res(x):
        vol, cob, g = _displacement(v, f, x[0], x[1], cg, rho)
        return np.array([(vol - target) / target, (cob[0] - g[0]) / length])

    r = res(x)
    for _ in range(60):
        if np.max(np.abs(r)) < tol:
            break
        J = np.zeros((2, 2))
        h = (1e-5 * scale, 1e-6)
        for k in range(2):
            dx = np.zeros(2)
            dx[k] = h[k]
            J[:, k] = (res(x + dx) - r) / h[k]
        step = np.linalg.solve(J, -r)
        lam = 1.0
        while lam > 1e-3:
            xn = x + lam * step
            rn = res(xn)
            if np.max(np.abs(rn)) < np.max(np.abs(r)):
                break
            lam /= 2
        x, r = xn, rn
    if np.max(np.abs(r)) > 1e-6:
        raise ValueError(f"no equilibrium found for the mass {mass / 1000:.4g} t (residuals {r.tolist()}): the hull "
                         "cannot carry it, or the centre of gravity is outside its length")
    return float(x[0]), float(x[1])


# -- the model ----------------------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class HullModel:
    """One ship at its equilibrium waterline (module docstring). Body frame throughout.

    ``parts``: the closed pieces in the body frame (float32-exact vertices); ``mass`` [kg]; ``cog`` [3] [m] (body
    frame); ``radii`` (k_xx, k_yy, k_zz) [m] about G; ``draft_fwd``, ``draft_aft`` [m] at the perpendiculars,
    ``lbp`` [m] (distance between them); ``info``: the particulars as built (SI, for ``shipsim ship``);
    ``sources``: where each number comes from; ``weights``: the weight estimate (or empty); ``closed_form``: the
    ShipParticulars the closed-form RAOs use (None: derived from the hydrostatics); ``legacy_points``: the
    hull's own built-in point set (the box test hull's 100 hand-placed points), or None (derived from the mesh)."""

    name: str
    label: str
    parts: tuple
    mass: float
    cog: np.ndarray
    radii: tuple
    draft_fwd: float
    draft_aft: float
    lbp: float
    rho: float = RHO_SEAWATER
    info: dict = field(default_factory=dict)
    sources: dict = field(default_factory=dict)
    weights: tuple = ()
    closed_form: object = None
    legacy_points: object = None
    roll_damping: float = 0.10

    # -- meshes
    def mesh(self):
        """(vertices [V, 3], faces [F, 3]) of the whole ship, body frame (closed parts, outward normals)."""
        return combine([(p.vertices, p.faces) for p in self.parts])

    def mesh_sha256(self):
        from .meshops import mesh_sha256

        return mesh_sha256(*self.mesh())

    @property
    def hydro(self):
        """:class:`shipsim.ship.hydrostatics.Hydrostatics` of the wetted hull with this model's mass, G and radii
        (GM_T = KB + BM_T - KG from the hull itself)."""
        h = self.__dict__.get("_hydro")
        if h is None:
            from .hydrostatics import hydrostatics

            v, f = self.mesh()
            h = hydrostatics(v, f, rho=self.rho, mass=self.mass, kg=self.bem_kg(v), radii=self.radii)
            object.__setattr__(self, "_hydro", h)
        return h

    def bem_kg(self, vertices=None):
        """The ``kg`` argument of :func:`shipsim.ship.hydrostatics.hydrostatics` (and of the BEM solve) that puts G
        at this model's height: z_G plus the deepest draught of the mesh (that function's KG convention)."""
        v = self.mesh()[0] if vertices is None else vertices
        return float(self.cog[2] - min(0.0, float(v[:, 2].min())))

    def bem_inputs(self):
        """Keyword arguments of :func:`shipsim.motion.bem.bem_table` / ``compute_raos`` for this ship's loading:
        mass, kg (G's height, see :meth:`bem_kg`) and radii of gyration."""
        return {"mass": float(self.mass), "kg": self.bem_kg(), "radii": tuple(float(r) for r in self.radii)}

    @property
    def draft_mean(self):
        return 0.5 * (self.draft_fwd + self.draft_aft)

    @property
    def trim(self):
        """Trim [m]: draft aft less draft forward (> 0 by the stern)."""
        return self.draft_aft - self.draft_fwd

    def waterline_extent(self):
        """(length, beam) [m] of the waterplane."""
        from .meshops import clip_mesh

        v, f = clip_mesh(*self.mesh())
        wl = v[np.abs(v[:, 2]) < 1e-6]
        return float(np.ptp(wl[:, 0])), float(np.ptp(wl[:, 1]))

    def particulars(self):
        """:class:`shipsim.motion.rao.ShipParticulars` of the closed-form RAOs: the hull's own waterline length,
        waterline beam, mean draught, C_B = V / (L B T) and GM_T from its hydrostatics (or the hull's stated
        set, :attr:`closed_form`)."""
        if self.closed_form is not None:
            return self.closed_form
        from ..motion.rao import ShipParticulars

        h = self.hydro
        lwl, bwl = self.waterline_extent()
        t = max(self.draft_mean, 1e-3)
        cb = min(1.0, max(0.2, h.volume / (lwl * bwl * t)))
        return ShipParticulars(name=self.label, length=lwl, beam=bwl, draught=t, block_coefficient=cb,
                               gm=float(max(h.gm_t, 1e-3)), roll_damping=self.roll_damping,
                               max_speed=self.info.get("max_speed_m_s"),
                               source=f"shipsim.ship.model.{self.name}: hydrostatics of the hull mesh")

    def summary(self):
        """The ship as built and loaded (SI): what ``shipsim ship`` prints."""
        h = self.hydro
        lwl, bwl = self.waterline_extent()
        out = dict(self.info)
        out.update({
            "hull": self.name, "ship": self.label, "mesh_sha256": self.mesh_sha256(),
            "volume_m3": h.volume, "mass_kg": self.mass, "displacement_t": self.mass / 1000,
            "draft_fwd_m": self.draft_fwd, "draft_aft_m": self.draft_aft, "draft_mean_m": self.draft_mean,
            "trim_m": self.trim, "lbp_m": self.lbp, "lwl_m": lwl, "bwl_m": bwl,
            "block_coefficient": h.volume / (lwl * bwl * max(self.draft_mean, 1e-9)),
            "block_coefficient_lbp": h.volume / (self.lbp * bwl * max(self.draft_mean, 1e-9)),
            "waterplane_area_m2": h.waterplane_area,
            "waterplane_coefficient": h.waterplane_area / (lwl * bwl),
            "lcb_m": float(h.centre_of_buoyancy[0]), "kb_m": float(h.centre_of_buoyancy[2] + self.keel_depth()),
            "lcg_m": float(self.cog[0]), "kg_m": float(self.cog[2] + self.keel_depth()),
            "bm_t_m": h.bm_t, "bm_l_m": h.bm_l, "gm_t_m": h.gm_t, "gm_l_m": h.gm_l,
            "k_xx_m": self.radii[0], "k_yy_m": self.radii[1], "k_zz_m": self.radii[2],
            "height_m": float(self.mesh()[0][:, 2].max()),
        })
        return out

    def with_gm(self, gm):
        """This ship with its centre of gravity moved up or down so that GM_T = ``gm`` [m] (``ship.gm_m``: the
        loading changed; the hull and the waterline stay)."""
        import dataclasses

        h = self.hydro
        zg = (h.rho * (h.waterplane_moments[1] + h.volume * h.centre_of_buoyancy[2]) - self.mass * float(gm)) / self.mass
        cog = np.array([self.cog[0], self.cog[1], zg])
        out = dataclasses.replace(self, cog=cog, info={**self.info, "gm_m_given": float(gm)})
        if self.closed_form is not None:
            object.__setattr__(out, "closed_form", dataclasses.replace(self.closed_form, gm=float(gm)))
        return out

    def keel_depth(self):
        """Depth [m] of the baseline below the waterline at G's station (KG and KB are heights above it)."""
        return float(self.info.get("baseline_below_wl_at_g_m", -float(self.mesh()[0][:, 2].min())))


def _place(name, label, parts_ship, mass, cg, radii, lbp, *, guess, x_fp, x_ap, rho=RHO_SEAWATER, **kw):
    """Float construction-frame parts (list of Part) carrying mass at cg, and return the HullModel."""
    v, f = combine([(p.vertices, p.faces) for p in parts_ship])
    t_mid, trim = float_hull(v, f, mass, cg, rho, guess=guess)
    parts = tuple(Part(p.name, p.kind, _f32(to_body(p.vertices, t_mid, trim)), np.asarray(p.faces, np.int64))
                  for p in parts_ship)
    cog = to_body(np.asarray(cg, float)[None, :], t_mid, trim)[0]
    info = dict(kw.pop("info", {}))
    info["baseline_below_wl_at_g_m"] = float(t_mid - trim * cg[0]) * math.cos(math.atan(trim))
    info["trim_angle_deg"] = math.degrees(math.atan(trim))
    return HullModel(name=name, label=label, parts=parts, mass=float(mass), cog=cog, radii=tuple(radii),
                     draft_fwd=t_mid - trim * x_fp, draft_aft=t_mid - trim * x_ap, lbp=lbp, rho=rho, info=info,
                     **kw)


def _radii(inertia, mass):
    return tuple(float(math.sqrt(inertia[i, i] / mass)) for i in range(3))


# -- the LCU 1610 as built ------------------------------------------------------------------------------------------
def lcu_parts():
    """The LCU 1610's closed parts in the construction frame (x forward from midships, y to port, z above the
    baseline): flat-bottomed, vertical-sided hull with a raked forefoot and a rising run aft to a transom; solid
    bulwarks (wing walls) along both sides with the well deck open between them; the raised bow ramp, raked; the
    stern gate; the deckhouse on the starboard side aft, the pilot house on it with the radar on its roof, and the
    mast. Numbers: :data:`LCU_PARTICULARS`."""
    P = {k: v[0] for k, v in LCU_PARTICULARS.items()}
    L, B, D, H = P["lbp_m"], P["beam_m"], P["depth_m"], P["bulwark_top_m"]
    xf, xa = L / 2, -L / 2
    hb, tb = B / 2, P["bulwark_thickness_m"]
    hull = prism_y([(xa, P["transom_bottom_m"]), (xa + P["stern_run_m"], 0.0), (xf - P["bow_rake_m"], 0.0),
                    (xf, D), (xa, D)], -hb, hb)
    parts = [Part("hull", "hull", *hull),
             Part("bulwark_port", "bulwark", *box((xa, hb - tb, D), (xf, hb, H))),
             Part("bulwark_starboard", "bulwark", *box((xa, -hb, D), (xf, -hb + tb, H)))]
    tr = P["ramp_thickness_m"]
    over = (H - D) * math.tan(LCU_RAMP_RAKE)
    ramp = prism_y([(xf - tr, D), (xf, D), (xf + over, H), (xf + over - tr, H)], -hb + tb, hb - tb)
    parts.append(Part("bow_ramp", "ramp", *ramp))
    parts.append(Part("stern_gate", "gate", *box((xa, -hb + tb, D), (xa + tr, hb - tb, H))))
    # superstructure: heights from the published radar and mast heights above the design waterline, read at their
    # stations on the full-load waterline
    t_at = lambda x: P["draft_aft_m"] + (P["draft_fwd_m"] - P["draft_aft_m"]) * (x - xa) / L  # noqa: E731
    dx0, dx1 = P["deckhouse_x_m"]
    px0, px1 = P["pilothouse_x_m"]
    xm = P["mast_x_m"]
    xr = 0.5 * (px0 + px1)
    z_radar = P["radar_above_wl_m"] + t_at(xr)
    rs = P["radar_size_m"]
    z_roof = z_radar - rs
    parts.append(Part("deckhouse", "deckhouse", *box((dx0, -hb, D), (dx1, -hb + P["deckhouse_width_m"],
                                                                     P["deckhouse_top_m"]))))
    pw = P["pilothouse_width_m"]
    parts.append(Part("pilothouse", "pilothouse", *box((px0, -hb + 0.2, P["deckhouse_top_m"]),
                                                       (px1, -hb + 0.2 + pw, z_roof))))
    yr = -hb + 0.2 + pw / 2
    parts.append(Part("radar", "radar", *box((xr - rs / 2, yr - rs / 2, z_roof), (xr + rs / 2, yr + rs / 2, z_radar))))
    ms = P["mast_section_m"]
    z_mast = P["mast_above_wl_m"] + t_at(xm)
    ym = -hb + 0.2 + 0.25 * pw
    parts.append(Part("mast", "mast", *box((xm - ms / 2, ym - ms / 2, z_roof), (xm + ms / 2, ym + ms / 2, z_mast))))
    return parts


def lcu_weights(loading="full"):
    """The LCU 1610's weight estimate (construction frame), :class:`WeightItem` list. The lightship totals the
    fact file's 203.21 t and the full load its 381.02 t; the split into items, their centres and sizes are
    estimates (docs/ship-model.md); the cargo's longitudinal centre is fitted so that the equilibrium gives the
    published full-load drafts. The transverse centre is on the centre line: the starboard deckhouse is balanced
    by the outfit and stores to port (estimate)."""
    P = {k: v[0] for k, v in LCU_PARTICULARS.items()}
    L, B, D, H = P["lbp_m"], P["beam_m"], P["depth_m"], P["bulwark_top_m"]
    light = P["light_kg"]
    items = [
        WeightItem("hull structure", 120.0e3, (-1.0, 0.0, 1.30), (L, B, D),
                   "estimate: shell, bottom, 14 transverse bulkheads, framing at 1.75 ft, vehicle deck for 60-ton "
                   "tanks (uct); steel, all welded"),
        WeightItem("bulwark, port", 12.5e3, (0.0, B / 2 - 0.3, 3.10), (L, 0.6, H - D), "estimate: wing wall"),
        WeightItem("bulwark, starboard", 12.5e3, (0.0, -B / 2 + 0.3, 3.10), (L, 0.6, H - D), "estimate: wing wall"),
        WeightItem("bow ramp", 8.0e3, (L / 2 + 0.1, 0.0, 3.10), (0.3, B - 1.2, H - D), "estimate"),
        WeightItem("stern gate", 3.0e3, (-L / 2 + 0.15, 0.0, 3.10), (0.3, B - 1.2, H - D), "estimate"),
        WeightItem("machinery", 18.0e3, (-16.0, 0.0, 1.00), (8.0, 6.0, 1.5),
                   "estimate: 2 Detroit 12V-71 diesels, gears, shafts, Kort nozzles, rudders, generators "
                   "(fact_file: the engines and nozzles; the masses estimated)"),
        WeightItem("deckhouse, pilot house, mast", 15.0e3, (-14.5, -2.9, 4.80), (11.0, 3.2, 4.5),
                   "estimate: steel deckhouse on the starboard side aft (uct: house structure starboard only)"),
    ]
    outfit = light - sum(it.mass for it in items)
    my = -sum(it.mass * it.centre[1] for it in items)
    items.append(WeightItem("outfit and systems", outfit, (-8.0, my / outfit, 2.0), (30.0, 4.0, 2.0),
                            "estimate: anchor and A-frame, winches, piping, electrical, accommodation; the balance "
                            "of the fact file's 203.21 t lightship, placed to port so that the ship floats upright"))
    if loading == "light":
        return items
    if loading != "full":
        raise ValueError(f"loading: must be 'full' or 'light', got {loading!r}")
    dead = [WeightItem("fuel", 12.0e3, (-10.0, 0.0, 0.60), (10.0, 8.0, 0.8),
                       "estimate: diesel for 1200 nm at 8 kn (fact_file) in the double bottom"),
            WeightItem("water, stores, crew", 5.0e3, (-13.0, 0.0, 1.50), (6.0, 6.0, 1.5),
                       "estimate: 14 crew (fact_file), fresh water, lubricants, stores")]
    cargo = P["full_load_kg"] - light - sum(it.mass for it in dead)
    dead.append(WeightItem("cargo", cargo, (LCU_CARGO_X, 0.0, D + 1.2), (24.0, 3.6, 2.4),
                           "the balance of the fact file's 381.02 t full load (fact_file: 170 LT capacity; uct: three "
                           "tanks); its centre 1.2 m above the vehicle deck (estimate), its longitudinal centre "
                           "fitted to the published drafts"))
    return items + dead


#: the cargo's longitudinal centre [m, + forward of midships]: fitted so that the full-load equilibrium gives the
#: published drafts 1.19 m / 2.17 m (tests/test_ship_model.py re-derives it)
LCU_CARGO_X = 0.379


def lcu1610(loading="full"):
    """The LCU 1610 as built (:func:`lcu_parts`, :func:`lcu_weights`), floated at its equilibrium for ``loading``
    ``'full'`` (381.02 t) or ``'light'`` (203.21 t)."""
    key = ("lcu1610", loading)
    if key in _CACHE:
        return _CACHE[key]
    P = {k: v[0] for k, v in LCU_PARTICULARS.items()}
    items = lcu_weights(loading)
    mass, cg, inertia = mass_properties(items)
    L = P["lbp_m"]
    guess = ((P["draft_fwd_m"] + P["draft_aft_m"]) / 2, (P["draft_aft_m"] - P["draft_fwd_m"]) / L)
    if loading == "light":
        guess = (1.0, 0.01)
    info = {"max_speed_m_s": 11 * 1852 / 3600, "loa_m": P["loa_m"], "beam_m": P["beam_m"], "depth_m": P["depth_m"], "bulwark_top_m": P["bulwark_top_m"],
            "loading": loading, "published_draft_fwd_m": P["draft_fwd_m"], "published_draft_aft_m": P["draft_aft_m"],
            "published_mass_kg": P["full_load_kg"] if loading == "full" else P["light_kg"],
            "radar_above_wl_m": P["radar_above_wl_m"], "mast_above_wl_m": P["mast_above_wl_m"]}
    m = _place("lcu1610", f"LCU 1610 landing craft utility as built, {loading} load", lcu_parts(), mass, cg,
               _radii(inertia, mass), L, guess=guess, x_fp=L / 2, x_ap=-L / 2, info=info,
               sources={**LCU_SOURCES, **{k: v[1] for k, v in LCU_PARTICULARS.items()}}, weights=tuple(items))
    _CACHE[key] = m
    return m


_CACHE = {}


# -- the box test hull ----------------------------------------------------------------------------------------------
def landing_craft_hull(length_overall=41.1, beam=8.8, draught=1.9):
    """(vertices [V, 3] [m], faces [F, 3]) of the landing-craft hull (a few closed boxes)."""
    hl = length_overall / 2 - 1.0
    hb = beam / 2
    parts = [
        box((-hl, -hb, -draught), (hl, hb, 2.8)),  # hull to the wing-wall tops
        box((hl, -3.2, 0.8), (hl + 1.1, 3.2, 3.6)),  # bow ramp, raised
        box((-18.2, -4.3, 2.8), (-11.8, -0.9, 6.5)),  # pilothouse, aft starboard
        box((-15.15, -2.75, 6.5), (-14.85, -2.45, 12.0)),  # mast
    ]
    return combine(parts)


def box_hull(length=None, beam=None, draught=None, gm=None):
    """The box hull of earlier shipsim versions, kept as a named test hull: the hull box from keel to 2.8 m over
    the waterline length, a raised ramp box, the pilothouse and the mast (:func:`landing_craft_hull`
    with LOA = length + 2 m), floating free at its draught (mass rho V, Cb = 1), G from GM (default 3.0 m, the
    old assumption), radii 0.40 B, 0.25 L, 0.25 L. Its closed-form particulars stay the old LCU_1610 set (L 39 m,
    B 8.8 m, T 1.9 m, Cb 0.57, GM 3.0 m) when no dimension is changed, so that ``ship.hull: box`` reproduces the
    earlier results; its points are the old 100 hand-placed ones."""
    import dataclasses

    from ..motion.rao import LCU_1610
    from .hydrostatics import DEFAULT_RADII, hydrostatics
    from .scatterers import landing_craft_scatterers

    changed = any(x is not None for x in (length, beam, draught))
    L = 39.1 if length is None else float(length)
    B = 8.8 if beam is None else float(beam)
    T = 1.9 if draught is None else float(draught)
    gm_v = LCU_1610.gm if gm is None else float(gm)
    v, f = landing_craft_hull(length_overall=L + 2.0, beam=B, draught=T)
    h = hydrostatics(v, f, gm=gm_v, beam=LCU_1610.beam if not changed else B,
                     length=LCU_1610.length if not changed else L)
    part = dataclasses.replace(LCU_1610, gm=gm_v) if not changed else dataclasses.replace(
        LCU_1610, name="box test hull", length=L, beam=B, draught=T, block_coefficient=1.0, gm=gm_v)
    names = ["hull", "ramp", "pilothouse", "mast"]
    parts = tuple(Part(n, n, v[8 * i:8 * i + 8], f[12 * i:12 * i + 12] - 8 * i) for i, n in enumerate(names))
    radii = h.radii_of_gyration if not changed else (DEFAULT_RADII[0] * B, DEFAULT_RADII[1] * L, DEFAULT_RADII[2] * L)
    pts = landing_craft_scatterers(length_overall=L + 2.0, beam=B)
    return HullModel(name="box", label="box test hull (shipsim's earlier LCU stand-in)", parts=parts,
                     mass=h.mass, cog=h.centre_of_gravity, radii=tuple(radii), draft_fwd=T, draft_aft=T, lbp=L,
                     info={"note": "test hull: a box with Cb = 1 (670 t at the default size)"},
                     sources={"geometry": "shipsim.ship.hull.landing_craft_hull", "gm_m": "assumed 3.0 m"},
                     closed_form=part, legacy_points=pts, roll_damping=part.roll_damping)


# -- the Wigley hull ------------------------------------------------------------------------------------------------
def wigley(length=40.0, beam=4.0, draught=2.5, depth=None, kg=None, nx=40, nz=10):
    """The Wigley hull, y = (B/2) (1 - (2x/L)^2) (1 - (z/T)^2) for -T <= z <= 0 (Journee 1992, 'Experiments and
    calculations on four Wigley hull forms', TU Delft report 909: L/B = 10, B/T = 1.6 here by default; C_B =
    4/9), with vertical sides above the waterline to ``depth`` (default 1.6 T) and a flat deck. Floating free at
    its design draught (mass rho V, even keel); KG default T (G in the waterplane; the model tests' value is
    stated per case in that report), radii 0.40 B, 0.25 L, 0.25 L."""
    from .hydrostatics import DEFAULT_RADII

    L, B, T = float(length), float(beam), float(draught)
    Dk = 1.6 * T if depth is None else float(depth)
    xs = np.linspace(-L / 2, L / 2, nx + 1)
    zs = -T * np.cos(np.linspace(0, np.pi / 2, nz + 1))[::-1]  # finer near the waterline
    zs = np.concatenate([[-T], zs[1:]])
    zs = np.sort(np.unique(np.concatenate([np.linspace(-T, 0, nz + 1), [Dk]])))
    half = lambda x, z: (B / 2) * (1 - (2 * x / L) ** 2) * (1 - (np.minimum(z, 0) / T) ** 2)  # noqa: E731
    X, Z = np.meshgrid(xs, zs, indexing="ij")
    Y = half(X, Z)
    verts = []
    vid = {}

    def vert(x, y, z):
        key = (round(x, 9), round(y, 9), round(z, 9))
        if key not in vid:
            vid[key] = len(verts)
            verts.append(key)
        return vid[key]

    faces = []
    ni, nj = X.shape
    for side in (1.0, -1.0):
        for i in range(ni - 1):
            for j in range(nj - 1):
                a = vert(X[i, j], side * Y[i, j], Z[i, j])
                b = vert(X[i + 1, j], side * Y[i + 1, j], Z[i + 1, j])
                c = vert(X[i + 1, j + 1], side * Y[i + 1, j + 1], Z[i + 1, j + 1])
                d = vert(X[i, j + 1], side * Y[i, j + 1], Z[i, j + 1])
                tri = [[a, b, c], [a, c, d]] if side > 0 else [[a, c, b], [a, d, c]]
                faces += [t for t in tri if len(set(t)) == 3]
    # deck: the z = depth section, port to starboard
    for i in range(ni - 1):
        a = vert(X[i, -1], Y[i, -1], Dk)
        b = vert(X[i + 1, -1], Y[i + 1, -1], Dk)
        c = vert(X[i + 1, -1], -Y[i + 1, -1], Dk)
        d = vert(X[i, -1], -Y[i, -1], Dk)
        faces += [t for t in ([a, d, c], [a, c, b]) if len(set(t)) == 3]
    v = np.array(verts, float)
    f = np.array(faces, np.int64)
    # orient outward (port half has +y normals)
    from .meshops import _face_normals

    n, _ = _face_normals(v, f)
    c = v[f].mean(1)
    out = np.sign(np.einsum("ij,ij->i", n, c - np.array([0.0, 0.0, (Dk - T) / 2])))
    f = np.where((out < 0)[:, None], f[:, [0, 2, 1]], f)
    v = _f32(v)
    vol = RHO_SEAWATER * 0  # noqa: F841
    from .hydrostatics import hydrostatics

    kg_v = T if kg is None else float(kg)
    h = hydrostatics(v, f, kg=kg_v)
    radii = (DEFAULT_RADII[0] * B, DEFAULT_RADII[1] * L, DEFAULT_RADII[2] * L)
    return HullModel(name="wigley", label=f"Wigley hull L {L:g} m, B {B:g} m, T {T:g} m", parts=(Part("hull", "hull", v, f),),
                     mass=h.mass, cog=h.centre_of_gravity, radii=radii, draft_fwd=T, draft_aft=T, lbp=L,
                     info={"analytic_block_coefficient": 4 / 9, "depth_m": Dk},
                     sources={"form": "Wigley parabolic hull; Journee (1992), TU Delft Ship Hydromechanics report 909",
                              "kg_m": "estimate (default T)", "radii": "0.40 B, 0.25 L (shipsim defaults)"})


# -- the S-175 from its offsets -------------------------------------------------------------------------------------
#: the S-175's offsets, in the repository's shared data folder (never copied into the package)
S175_MGF = Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "s175" / "s175.mgf"


def read_mgf(path):
    """The sections of a ShipX MGF offsets file: (Lpp [m], [(x [m], points [n, 2] of (half-breadth, height above
    the baseline), deck to keel)]), in the file's axes (x aft, origin at Lpp/2; its PROVENANCE.md)."""
    path = Path(path)
    try:
        lines = [ln.strip() for ln in path.read_text(encoding="ascii").splitlines()]
    except OSError as e:
        raise ConfigError(f"ship.hull: s175: {path}: {e.strerror or e}") from None
    toks = [t for t in lines[1:] if t]
    try:
        lpp = float(toks[0])
        k = 1
        secs = []
        while k < len(toks):
            int(toks[k])
            x = float(toks[k + 1])
            n = int(toks[k + 2])
            pts = np.array([[float(a) for a in toks[k + 3 + i].split()] for i in range(n)])
            secs.append((x, pts))
            k += 3 + n
    except (ValueError, IndexError):
        raise ConfigError(f"{path}: not a ShipX MGF offsets file (expected Lpp, then sections of x, n and n "
                          "offset pairs)") from None
    return lpp, secs


def s175(path=None, girth_points=24):
    """The S-175 container ship from its ShipX offsets (:data:`S175_MGF`, MSS-Capytaine; format in the data
    folder's PROVENANCE.md): sections lofted (each resampled to ``girth_points`` by girth, keel to deck edge),
    mirrored, closed by a deck at 11 m, the transom and the stem. Loading of ShipX's input.hyd (design waterline
    9.5 m even keel): mass 24,609.62 t, LCG 84.953 m forward of the AP (2.547 m aft of Lpp/2), VCG 9.55 m above
    the baseline, radii 8.331 m, 42.0 m, 42.0 m; floated at its own equilibrium."""
    p = Path(path) if path is not None else S175_MGF.resolve()
    if not p.is_file():
        raise ConfigError(f"ship.hull: s175: the offsets file {p} is not there (the repository's shared data "
                          "folder, ../shared/data/s175/, beside the checkout)")
    lpp, secs = read_mgf(p)
    rings = []
    for x, pts in sorted(secs, key=lambda s: -s[0]):  # aft (x_file > 0) first: body x = -x_file ascending
        yz = pts[::-1]  # keel to deck
        if yz[0, 0] > 1e-6:
            yz = np.vstack([[0.0, yz[0, 1]], yz])
        s = np.concatenate([[0], np.cumsum(np.hypot(np.diff(yz[:, 0]), np.diff(yz[:, 1])))])
        sg = np.linspace(0, s[-1], girth_points)
        rings.append((-x, np.interp(sg, s, yz[:, 0]), np.interp(sg, s, yz[:, 1])))
    verts, faces = [], []
    n = girth_points
    for x, y, z in rings:
        for yy, zz in zip(y, z):
            verts.append((x, yy, zz))
        for yy, zz in zip(y, z):
            verts.append((x, -yy, zz))
    ns = len(rings)
    idx = lambda i, j, side: i * 2 * n + side * n + j  # noqa: E731
    for i in range(ns - 1):
        for j in range(n - 1):
            a, b, c, d = idx(i, j, 0), idx(i + 1, j, 0), idx(i + 1, j + 1, 0), idx(i, j + 1, 0)
            faces += [[a, b, c], [a, c, d]]
            a, b, c, d = idx(i, j, 1), idx(i + 1, j, 1), idx(i + 1, j + 1, 1), idx(i, j + 1, 1)
            faces += [[a, c, b], [a, d, c]]
        # deck strip between the deck edges
        a, b, c, d = idx(i, n - 1, 0), idx(i + 1, n - 1, 0), idx(i + 1, n - 1, 1), idx(i, n - 1, 1)
        faces += [[a, b, c], [a, c, d]]
    for i, sgn in ((0, 1), (ns - 1, -1)):  # end caps: the section polygon, port and starboard halves
        ring = [idx(i, j, 0) for j in range(n)] + [idx(i, j, 1) for j in range(n - 1, -1, -1)]
        for k in range(1, len(ring) - 1):
            faces.append([ring[0], ring[k], ring[k + 1]] if sgn < 0 else [ring[0], ring[k + 1], ring[k]])
    from .meshops import _merge_vertices

    v, f = _merge_vertices(np.array(verts, float), np.array(faces, np.int64))
    # orientation check: outward normals give a positive volume
    cr = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    if np.einsum("fi,fi->", v[f[:, 0]], cr) < 0:
        f = f[:, [0, 2, 1]]
    mass = 24609.62e3
    cg = np.array([84.953 - lpp / 2, 0.0, 9.55])
    model = _place("s175", "S-175 container ship (ShipX offsets, design waterline)", [Part("hull", "hull", v, f)],
                   mass, cg, (8.331, 42.0, 42.0), lpp, guess=(9.5, 0.0), x_fp=lpp / 2, x_ap=-lpp / 2,
                   info={"published_draft_m": 9.5, "published_gm_t_m": 0.996, "published_volume_m3": mass / 1025.0},
                   sources={"offsets": str(p), "loading": "ShipX input.hyd (MSS toolbox): displacement 24609.62 t, "
                            "LCG 84.953 m, VCG 9.55 m, r44 8.331 m, r55 = r66 42.0 m"})
    return model


# -- a ship from its particulars --------------------------------------------------------------------------------------
def parametric(spec):
    """A ship from its particulars (``ship.parametric``; :class:`shipsim.config.Parametric`): a hard-chined hull of
    length ``length_m`` (between perpendiculars), ``beam_m`` and ``depth_m``, flat bottom and vertical sides over
    the middle body, ``section``: ``box`` (vertical sides) or ``vee`` (deadrise ``deadrise_deg``), the bow and
    stern as straight rakes whose lengths are solved for ``block_coefficient`` at ``draught_m`` (``bow`` and
    ``stern``: ``raked`` or ``transom``), the superstructure as boxes (x, y, z of the centre, length, width,
    height, z above the baseline), and a mast (x, y, top height above the baseline, section). Loading: the mass
    displaced at the design draught (even keel), KG ``kg_m`` (default: 0.6 of the depth... stated in the
    config), radii 0.40 B, 0.25 L, 0.25 L unless given."""
    from scipy.optimize import brentq

    from .hydrostatics import DEFAULT_RADII, hydrostatics

    s = spec if isinstance(spec, dict) else spec.model_dump()
    L, B, T, D = float(s["length_m"]), float(s["beam_m"]), float(s["draught_m"]), float(s["depth_m"])
    if not T < D:
        raise ConfigError(f"ship.parametric.draught_m: must be below depth_m ({D:g}), got {T:g}")
    cb = float(s.get("block_coefficient") or 0.0)
    xf, xa = L / 2, -L / 2
    vee = s.get("section", "box") == "vee"
    dr = math.radians(float(s.get("deadrise_deg") or 0.0)) if vee else 0.0
    stern_h = T * float(s.get("transom_immersion", 0.3)) if s.get("stern", "transom") == "transom" else T
    bow_raked = s.get("bow", "raked") == "raked"

    def hull(frac):
        """frac: the rake lengths as fractions of L (bow 2/3 of it, stern 1/3)."""
        lb = (2 / 3) * frac * L if bow_raked else 1e-3 * L
        ls = (1 / 3) * frac * L
        prof = [(xa, max(0.0, T - stern_h) if s.get("stern", "transom") == "transom" else T), (xa + ls, 0.0),
                (xf - lb, 0.0), (xf, D if bow_raked else 0.0)]
        if not bow_raked:
            prof = prof[:3] + [(xf, 0.0), (xf, D)]
        prof.append((xa, D))
        if s.get("stern", "transom") != "transom":
            prof[0] = (xa, T * 1.0)
        v, f = prism_y(_dedupe(prof), -B / 2, B / 2)
        if vee and dr > 0:
            v = v.copy()
            lift = np.abs(v[:, 1]) * math.tan(dr)  # chine at the side, keel on the centre line: sides stay vertical
            v[:, 2] = np.where(v[:, 2] < T, v[:, 2] + lift * (1 - v[:, 2] / D), v[:, 2])
        return v, f

    def volume(frac):
        v, f = hull(frac)
        return hydrostatics(v - np.array([0, 0, T]), f).volume

    target = cb * L * B * T if cb > 0 else None
    frac = 0.3
    if target is not None:
        full = volume(1e-3)
        if target > full * (1 + 1e-9):
            raise ConfigError(f"ship.parametric.block_coefficient: {cb:g} is above the fullest hull of this section "
                              f"({full / (L * B * T):.3f})")
        lo = volume(0.999)
        if target < lo:
            raise ConfigError(f"ship.parametric.block_coefficient: {cb:g} is below the finest hull of this form "
                              f"({lo / (L * B * T):.3f}); lower the draught or choose raked ends")
        frac = brentq(lambda q: volume(q) - target, 1e-3, 0.999, xtol=1e-8)
    v, f = hull(frac)
    parts = [Part("hull", "hull", v, f)]
    for k, blk in enumerate(s.get("superstructure") or []):
        b = blk if isinstance(blk, dict) else blk.model_dump()
        c = np.array([b["x_m"], b.get("y_m", 0.0), 0.0])
        lo = (c[0] - b["length_m"] / 2, c[1] - b["width_m"] / 2, b["z_m"])
        hi = (c[0] + b["length_m"] / 2, c[1] + b["width_m"] / 2, b["z_m"] + b["height_m"])
        parts.append(Part(b.get("name") or f"block{k}", "superstructure", *box(lo, hi)))
    mast = s.get("mast")
    if mast:
        m = mast if isinstance(mast, dict) else mast.model_dump()
        ms = float(m.get("section_m", 0.3))
        z0 = float(m["base_m"]) if m.get("base_m") is not None else D
        parts.append(Part("mast", "mast", *box((m["x_m"] - ms / 2, m.get("y_m", 0.0) - ms / 2, z0),
                                               (m["x_m"] + ms / 2, m.get("y_m", 0.0) + ms / 2, m["top_m"]))))
    vall, fall = combine([(p.vertices, p.faces) for p in parts])
    hv, hf = parts[0].vertices, parts[0].faces
    h0 = hydrostatics(hv - np.array([0, 0, T]), hf)
    mass = h0.volume * RHO_SEAWATER
    kg = float(s.get("kg_m") if s.get("kg_m") is not None else 0.6 * D)
    cg = np.array([h0.centre_of_buoyancy[0], 0.0, kg])
    radii = s.get("radii_m") or (DEFAULT_RADII[0] * B, DEFAULT_RADII[1] * L, DEFAULT_RADII[2] * L)
    info = {"design_draught_m": T, "depth_m": D, "design_block_coefficient": cb or None, "rake_fraction": frac}
    return _place("parametric", str(s.get("name") or "parametric ship"), parts, mass, cg, tuple(radii), L,
                  guess=(T, 0.0), x_fp=xf, x_ap=xa, info=info,
                  sources={"particulars": "ship.parametric (the user's)", "kg_m": "ship.parametric.kg_m or 0.6 depth "
                           "(estimate)", "radii": "ship.parametric.radii_m or 0.40 B, 0.25 L (shipsim defaults)"})


def _dedupe(prof):
    out = []
    for p in prof:
        if not out or math.hypot(p[0] - out[-1][0], p[1] - out[-1][1]) > 1e-9:
            out.append(p)
    if math.hypot(out[0][0] - out[-1][0], out[0][1] - out[-1][1]) < 1e-9:
        out.pop()
    return out


# -- a mesh file --------------------------------------------------------------------------------------------------
def from_mesh(path, gm=None, kg=None, mass=None, radii=None):
    """A hull mesh file (PLY/OBJ, body frame, metres, calm waterline z = 0) as a model: floating free at the
    waterline as given (mass rho V unless ``mass``), G above B at ``kg`` or from ``gm`` (default: the LCU_1610
    particulars' GM, as the BEM of a mesh hull has always taken), radii 0.40 B, 0.25 L, 0.25 L unless given."""
    from ..motion.rao import LCU_1610
    from .hydrostatics import hydrostatics
    from .mesh import check_hull, read_hull_mesh

    v, f = read_hull_mesh(path)
    # the mesh checks of every surface model (units, orientation) before anything is built from it: a hull in
    # millimetres would otherwise reach the point builder (whose work grows with the hull's area)
    v, f, _notes = check_hull(path, v, f)
    v = _f32(v)
    if gm is None and kg is None:
        gm = LCU_1610.gm
    h = hydrostatics(v, f, mass=mass, gm=gm, kg=kg, radii=radii)
    t = float(-v[:, 2].min())
    lwl = float(np.ptp(v[np.abs(v[:, 2]) < 1e-6][:, 0])) if np.any(np.abs(v[:, 2]) < 1e-6) else float(np.ptp(v[:, 0]))
    return HullModel(name="mesh", label=f"hull mesh {Path(path).name}", parts=(Part("hull", "hull", v, f),),
                     mass=h.mass, cog=h.centre_of_gravity, radii=h.radii_of_gyration, draft_fwd=t, draft_aft=t,
                     lbp=lwl, info={"path": str(path)},
                     sources={"mesh": str(path), "gm_m": "ship.gm_m or the LCU_1610 default 3.0 m"})


def mesh_file(model, folder=None):
    """A PLY file of the model's mesh (the ``po`` and Sionna backends' hull): the packaged ``lcu1610.ply`` when it
    is this mesh, else a content-addressed file in the cache (``$SHIPSIM_CACHE_DIR/hulls`` or
    ``~/.cache/shipsim/hulls``), written atomically once. Returns the path (str)."""
    from ..resources import mesh_path
    from .mesh import read_mesh, write_ply

    v, f = model.mesh()
    packaged = mesh_path("lcu1610.ply")
    if model.name == "lcu1610" and model.info.get("loading") == "full" and packaged.is_file():
        pv, pf = read_mesh(packaged)
        if pv.shape == v.shape and pf.shape == f.shape and np.array_equal(pv, v) and np.array_equal(pf, f):
            return str(packaged)
    if folder is None:
        from .. import cache

        folder = cache.root() / "hulls"
    folder = Path(folder)
    digest = hashlib.sha256(np.ascontiguousarray(v, "<f8").tobytes() + np.ascontiguousarray(f, "<i8").tobytes())
    path = folder / f"{model.name}_{digest.hexdigest()[:20]}.ply"
    if not path.is_file():
        from ..io import atomic_write

        folder.mkdir(parents=True, exist_ok=True)
        atomic_write(path, lambda tmp: write_ply(tmp, v, f), overwrite=True)
    return str(path)
