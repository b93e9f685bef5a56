"""Sionna RT backend: the Mitsuba scene re-posed on every pulse, paths from ``sionna.rt.rcs.RCSSolver``.

Per pulse the hull's vertex positions are written from a float64 body-frame copy into the Mitsuba scene
parameters, the sensing target's orientation is set as an opaque Dr.Jit value (so no kernel is recompiled for a
new pose) and its scattering points are placed at their float64 poses. Sionna decides which paths exist and gives
their amplitudes (spreading, sea-water Fresnel reflection, polarisation); the path **lengths** are rebuilt in
float64 from the interaction vertices with the exact scatterer positions (``length_mode='float64'``, default),
because Sionna's float32 delays carry phase noise of the order of the micro-Doppler phase step at km ranges.
``length_mode='float32'`` keeps Sionna's own c*tau (for the accuracy benchmark).

Facts used (Sionna RT 2.2.0): ``Paths.a`` excludes the propagation phase; ``interactions`` marks the sensing event
with 16 and specular reflections with 1; ``primitives`` at the sensing depth is the point index; the target's own
hull never shadows its own points; ``SBCandidateGenerator.MIN_SPEC_COUNT_SIZE`` (1e6) sizes a per-source hash
table, lowered here to 2^14 (with no missing paths in the validation tests); ``objects`` holds the scene object
id of each interaction (``SceneObject.object_id``, which differs between loads) and ``primitives`` the face index
within that object's mesh (``merge_shapes=False``); the target's hull does shadow the legs of paths that bounce on
another shape (a wall), while its own exclusion box keeps it out of the line-of-sight and sea legs.

Columns: the four flat-sea kinds of every point first (column = kind * N + scatterer, kinds as
:data:`shipsim.paths.PATH_KINDS`), then one column per further (point, bounce surfaces) that any trace of the block
found: kind ``SCENE_KIND`` (4, "scene"), a path with a specular bounce on a shape other than the sea (a pier wall,
another ship) on one or both legs, keyed by the bounce shapes and their planes (coplanar faces of a shape are one
surface), so a path keeps its column while its bounce point moves across a wall's triangles.

Flat-sea paths (``sionna.sea_paths: analytic``, the default): for every point the specular point on the plane
z = 0 is computed analytically (the image method's geometry and sea-water Fresnel gains) and the legs radar-sea,
sea-point and point-radar are tested by Mitsuba ray casts against the scene's shapes other than the ship and the
sea, on every pulse. Sionna then traces only what the flat sea cannot give (line of sight, and every path with a
bounce on another shape). ``traced`` keeps Sionna's sampled search for the sea paths too (which misses some paths
of points near the water, docs/models.md).
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from ..backends.base import Backend
from ..config import Sionna as SionnaOptions
from ..constants import C0
from ..errors import ConfigError, ShipsimError
from ..paths import PathTable
from .llvm import init_mitsuba

SENSING, SPECULAR = 16, 1
#: PathTable kind of a path with a bounce on a scene shape other than the sea (:data:`shipsim.paths.PATH_KINDS`)
SCENE_KIND = 4


def face_planes(V, F):
    """Planes of a triangle mesh: (unit normal [F, 3], offset [F] (n . x = d) of every face, plane group [F] int:
    the coplanar faces share a group, -1 for a degenerate face). ``V`` [Nv, 3] [m], ``F`` [F, 3]. The normal's
    sign is fixed (first non-zero component positive), so the winding does not matter."""
    V = np.asarray(V, np.float64)
    F = np.asarray(F, np.int64)
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    nrm = np.cross(b - a, c - a)
    ln = np.linalg.norm(nrm, axis=1)
    ok = ln > 0
    nrm = np.where(ok[:, None], nrm / np.where(ok, ln, 1.0)[:, None], 0.0)
    first = np.argmax(np.abs(nrm) > 1e-12, axis=1)
    sgn = np.where(nrm[np.arange(len(F)), first] < 0, -1.0, 1.0)
    nrm = nrm * sgn[:, None]
    d = np.einsum("fi,fi->f", nrm, a)
    q = np.concatenate([np.round(nrm * 1e5), np.round(d * 1e3)[:, None]], axis=1)
    _, group = np.unique(q, axis=0, return_inverse=True)
    return nrm, d, np.where(ok, group.ravel(), -1)


def scene_files(scene=None, hull_mesh=None):
    """(scene XML, hull mesh) paths: the given ones, or the packaged landing-craft scene and its hull. The hull
    mesh defaults to ``meshes/lcu1610.ply`` beside the scene. One-line errors name the missing file."""
    from ..resources import scene_path

    xml = Path(scene) if scene else scene_path()
    if not xml.is_file():
        raise ConfigError(f"scene: {xml}: scene file not found")
    hull = Path(hull_mesh) if hull_mesh else xml.parent / "meshes" / "lcu1610.ply"
    if not hull.is_file():
        raise ConfigError(f"ship.hull_mesh: {hull}: file not found")
    return xml, str(hull)


def euler_from_matrix(R):
    """(roll, pitch, yaw) [rad] of R = Rz(yaw) Ry(pitch) Rx(roll), shape [..., 3, 3] -> 3 x [...]."""
    yaw = np.arctan2(R[..., 1, 0], R[..., 0, 0])
    pitch = -np.arcsin(np.clip(R[..., 2, 0], -1.0, 1.0))
    roll = np.arctan2(R[..., 2, 1], R[..., 2, 2])
    return roll, pitch, yaw


class SionnaBackend(Backend):
    """Sionna RT backend: :meth:`paths` gives 4 columns per scatterer (kind-major: column = kind * N + scatterer;
    kinds as :data:`shipsim.paths.PATH_KINDS`), then one column (kind :data:`SCENE_KIND`) per path with a bounce
    on a scene shape other than the sea that a trace of the block found (module docstring).

    Re-tracing (``context.options``: :class:`shipsim.config.Sionna`; the schedule is
    :func:`shipsim.backends.retrace.trace_plan`): ``every`` traces every pulse; ``fixed`` every ``retrace_every``
    pulses; ``adaptive`` (default) traces again when the pose has turned by more than ``retrace_angle_deg`` or
    moved by more than ``retrace_translation_m`` since the last trace, when the set of visible paths may have
    changed (a scatterer crossed the sea surface, or its flat-sea reflection point moved into or out of the
    target's exclusion box, widened by ``retrace_box_margin_m``), or after ``retrace_max_pulses``. Between traces
    the path set and gains come from the bracketing traces (gains interpolated linearly) and every pulse's lengths
    and Doppler are exact float64 values from its own scatterer positions and the traced virtual sources.
    """

    name = "sionna"
    description = "Sionna RT ray tracing of a Mitsuba scene (the ship, the sea and any further shapes), re-posed every pulse"
    options_model = SionnaOptions
    requires = ("sionna.rt", "mitsuba", "drjit")
    progress_within_blocks = True
    #: optional callable(pulses traced so far in the block): progress within a block (traces are slow)
    on_progress = None

    def set_progress(self, callback):
        self.on_progress = callback

    def __init__(self, context, spec_count_size=2**14, exclusion_pad=0.25, retrace=None):
        from ..backends.retrace import RetracePolicy

        super().__init__(context)
        sc = context.options if context.options is not None else SionnaOptions()
        radar, scatterers, sea = context.radar, context.scatterers, context.sea
        polarization = sea.polarization
        length_mode = sc.length_mode
        self.policy = RetracePolicy(retrace or sc.retrace, sc.retrace_every, math.radians(sc.retrace_angle_deg),
                                    sc.retrace_translation_m, sc.retrace_max_pulses, sc.retrace_box_margin_m)
        samples_per_sp = sc.samples_per_sp
        self.mi = mi = init_mitsuba()
        import drjit as dr
        from sionna.rt import PlanarArray, RadioMaterial, Receiver, Transmitter, load_scene
        from sionna.rt.path_solvers.sb_candidate_generator import SBCandidateGenerator
        from sionna.rt.rcs import ConstantCPM, ConstantRCS, RCSSolver, ScatteringModel, SensingTarget

        from ..sea.water import effective_conductivity, seawater_permittivity
        from ..ship.mesh import read_mesh

        self.dr = dr
        self.radar = radar
        self.scat = scatterers
        self.length_mode = length_mode
        self.samples_per_sp = int(samples_per_sp)
        self.reflect = bool(sea.reflect)
        self.sea = sea
        self.wavelength = float(radar.wavelength)
        self.eps = complex(sea.permittivity)
        SBCandidateGenerator.MIN_SPEC_COUNT_SIZE = int(spec_count_size)
        xml, hull_ply = scene_files(context.scene, context.hull_mesh)
        self.hull_body, _ = read_mesh(hull_ply)
        scene = load_scene(str(xml), merge_shapes=False)
        scene.frequency = radar.carrier
        #: the scene's shapes besides the ship and the sea (walls, other ships): their bounces are traced
        self.extra = sorted(n for n in scene.objects if n not in ("ship", "sea"))
        self.sea_analytic = self.reflect and getattr(sc, "sea_paths", "analytic") == "analytic"
        if self.sea_analytic and scene.get("sea") is not None:
            zs = np.asarray(mi.traverse(scene.get("sea").mi_mesh)["vertex_positions"], np.float64)[2::3]
            if zs.size and np.max(np.abs(zs)) > 1e-3:
                import warnings

                warnings.warn(f"{xml}: the sea shape is not the plane z = 0 (|z| up to {np.max(np.abs(zs)):.3g} m): "
                              "sionna.sea_paths: traced is used", stacklevel=2)
                self.sea_analytic = False
        # Sionna traces what the analytic flat sea cannot give: line of sight, and the bounces on other shapes
        self.max_depth = 3 if (self.extra or (self.reflect and not self.sea_analytic)) else 1
        # with max_depth 1 the sea would only hide points below it (apply_rules does that), and points within float32
        # rounding of the water line (Sionna's line of sight would flicker there): it is left out
        keep_sea = self.reflect and (not self.sea_analytic or bool(self.extra))
        self._sea_update = None
        drop = ["ship"] + ([] if keep_sea else ["sea"])
        if self.reflect and scene.get("sea") is None:
            raise ShipsimError(f"{xml}: the scene has no shape 'sea' (id mesh-sea) for sea.reflect: true")
        scene.remove([n for n in drop if scene.get(n) is not None])
        if self.reflect:
            if sea.explicit:
                eps_re = float(sea.permittivity_real)
                sig = float(sea.conductivity_s_m if sea.conductivity_s_m is not None else 0.0)
                mat = RadioMaterial("sea_water_cfg", relative_permittivity=eps_re, conductivity=sig, thickness=10.0)
            else:
                tc, sp = float(sea.temperature_c), float(sea.salinity_psu)

                def update(freq):
                    f = float(freq[0]) if hasattr(freq, "__len__") else float(freq)
                    return (mi.Float(float(seawater_permittivity(f, tc, sp).real)),
                            mi.Float(float(effective_conductivity(f, tc, sp))))

                mat = RadioMaterial("sea_water_p527", thickness=10.0, frequency_update_callback=update)
                self._sea_update = update
            if keep_sea:
                scene.get("sea").radio_material = mat
            elif self._sea_update is not None:  # outside the scene: its values set here and in set_frequency
                mat.relative_permittivity, mat.conductivity = update(radar.carrier)
            self.sea_material = mat
        arr = PlanarArray(num_rows=1, num_cols=1, pattern="iso", polarization=polarization)
        scene.tx_array = arr
        scene.rx_array = arr
        rp = [float(x) for x in radar.position]
        scene.add([Transmitter(name="radar_tx", position=mi.Point3f(*rp)),
                   Receiver(name="radar_rx", position=mi.Point3f(*rp))])
        p0 = np.asarray(scatterers.positions, np.float32)
        model = ScatteringModel(mi.Point3f(p0[:, 0], p0[:, 1], p0[:, 2]), rcs=ConstantRCS(sigma=1.0),
                                cpm=ConstantCPM())
        class PosedTarget(SensingTarget):
            """Sionna's ``position`` is the AABB centre of the current mesh, returned as a new Dr.Jit literal on
            every call: a moving ship then recompiles the kernels that use it on every pose, and for an
            asymmetric hull the rotated AABB centre is not the rotated body-box centre, so the target's exclusion
            box would be misplaced (its own hull then shadows points on its faces). shipsim sets the pose centre
            itself: the reference point plus the rotated body-box centre, as an opaque value."""

            @property
            def position(self):
                pc = getattr(self, "_shipsim_centre", None)
                return pc if pc is not None else SensingTarget.position.fget(self)

            @position.setter
            def position(self, value):
                SensingTarget.position.fset(self, value)

        self.target = PosedTarget(name="ship", scattering_model=model, fname=str(hull_ply))
        bb = self.target._lcs_bbox
        self.box_centre = 0.5 * (np.array([bb.min.x, bb.min.y, bb.min.z], float).ravel()
                                 + np.array([bb.max.x, bb.max.y, bb.max.z], float).ravel())
        pad = float(exclusion_pad)  # float32 margin: points on the hull's faces stay inside the box
        self.target._lcs_bbox = mi.BoundingBox3f(bb.min - pad, bb.max + pad)
        self.half_extents = 0.5 * (np.array([bb.max.x, bb.max.y, bb.max.z], float).ravel()
                                   - np.array([bb.min.x, bb.min.y, bb.min.z], float).ravel()) + pad
        scene.add(self.target)
        self.scene = scene
        self.params = scene.mi_scene_params
        self.key = self.target.mi_mesh.id() + ".vertex_positions"
        if self.key not in self.params:
            raise ShipsimError(f"sionna: scene parameter {self.key!r} not found")
        self.solver = RCSSolver()
        self.sqrt_rcs = np.sqrt(scatterers.rcs)
        self.stats = {"solves": 0, "solve_s": 0.0, "pose_s": 0.0, "extract_s": 0.0, "rays": 0, "cast_s": 0.0}
        # static shapes (everything but the target): names and the planes of their faces, by object id
        self.shape_name, self.planes = {}, {}
        for name, obj in scene.objects.items():
            if name == "ship":
                continue
            prm = mi.traverse(obj.mi_mesh)
            V = np.asarray(prm["vertex_positions"], np.float64).reshape(-1, 3)
            F = np.asarray(prm["faces"], np.int64).reshape(-1, 3)
            oid = int(obj.object_id)
            self.shape_name[oid] = name
            self.planes[oid] = face_planes(V, F)
        self.sea_id = next((o for o, nm in self.shape_name.items() if nm == "sea"), -1)
        self._occluders = None
        if self.sea_analytic and self.extra:  # a Mitsuba scene of the shapes that can hide a sea leg
            shapes = {}
            for name in self.extra:
                prm = mi.traverse(scene.get(name).mi_mesh)
                V = np.asarray(prm["vertex_positions"], np.float32).reshape(-1, 3)
                F = np.asarray(prm["faces"], np.uint32).reshape(-1, 3)
                mesh = mi.Mesh(name, len(V), len(F), has_vertex_normals=False, has_vertex_texcoords=False)
                mp = mi.traverse(mesh)
                mp["vertex_positions"] = dr.ravel(mi.Point3f(V.T))
                mp["faces"] = dr.ravel(mi.Vector3u(F.T))
                mp.update()
                shapes[name] = mesh
            self._occluders = mi.load_dict({"type": "scene", **shapes})
        #: the keys of the last block's columns (diagnostics): (kind, point) or (4, point, in surface, out surface)
        self.last_columns = []

    def set_frequency(self, frequency):
        """Change the carrier [Hz] and update the frequency-dependent materials. (Sionna RT 2.2's
        ``Scene.frequency`` setter raises once a SensingTarget is in the scene: its AbsorberRadioMaterial has no
        ``frequency_update``.)"""
        from ..backends.image_method import sea_permittivity

        self.scene._frequency = self.mi.Float(float(frequency))
        self.wavelength = C0 / float(frequency)
        sea = self.sea
        if sea.explicit:
            self.eps = sea_permittivity(float(frequency), sea.permittivity_real, sea.conductivity_s_m)
        else:
            self.eps = sea_permittivity(float(frequency), temperature_c=sea.temperature_c,
                                        salinity_psu=sea.salinity_psu)
        for mat in self.scene.radio_materials.values():
            if hasattr(mat, "frequency_update"):
                mat.frequency_update()
        mat = getattr(self, "sea_material", None)
        if mat is not None and self._sea_update is not None and mat.scene is None:
            mat.relative_permittivity, mat.conductivity = self._sea_update(float(frequency))

    # -- one pose -------------------------------------------------------------------------------------------
    def set_pose(self, ref, R, points_world):
        """Write the hull vertices and scattering points for one pose (ref [3] [m], R [3, 3], points [N, 3])."""
        mi, dr = self.mi, self.dr
        v = ref[None, :] + self.hull_body @ R.T
        self.params[self.key] = dr.ravel(mi.Point3f(v.T.astype(np.float32)))
        self.params.update()
        roll, pitch, yaw = euler_from_matrix(R)
        # from a memory buffer, never from Python literals: a literal pose would be baked into the kernels
        o = mi.Point3f(np.array([[yaw], [pitch], [roll]], dtype=np.float32))
        dr.make_opaque(o)
        self.target._orientation = o
        c = ref + R @ self.box_centre  # centre of the posed body box (float64)
        pc = mi.Point3f(c.reshape(3, 1).astype(np.float32))
        dr.make_opaque(pc)
        self.target._shipsim_centre = pc
        c = np.asarray(pc.numpy(), np.float64).ravel()  # the float32 value Sionna will use
        lcs = (points_world - c[None, :]) @ R
        self.target.scattering_model.spst.lcs_positions = mi.Point3f(lcs.T.astype(np.float32))

    def solve(self):
        """Trace the current pose. Returns a dict of numpy arrays from Sionna's Paths."""
        paths = self.solver(self.scene, max_depth=self.max_depth, samples_per_sp=self.samples_per_sp,
                            buffer_size_per_sp=max(16, 4 * self.max_depth), los=True, specular_reflection=True,
                            refraction=False, seed=1)
        a_re, a_im = paths.a
        out = {"a": (np.asarray(a_re.numpy()) + 1j * np.asarray(a_im.numpy())).reshape(-1),
               "tau": np.asarray(paths.tau.numpy()).reshape(-1),
               "inter": np.asarray(paths.interactions.numpy()).reshape(self.max_depth, -1),
               "prim": np.asarray(paths.primitives.numpy()).reshape(self.max_depth, -1),
               "obj": np.asarray(paths.objects.numpy()).reshape(self.max_depth, -1).astype(np.int64),
               "vert": np.asarray(paths.vertices.numpy(), dtype=np.float64).reshape(self.max_depth, -1, 3)}
        if "valid" in dir(paths):
            out["valid"] = np.asarray(paths.valid.numpy()).reshape(-1).astype(bool)
        return out

    # -- one pulse -> path table row ----------------------------------------------------------------------
    def _row(self, sol, pts):
        """One traced pose -> {column key: (complex gain, virtual source of the in-leg [3], of the out-leg [3],
        Sionna's float32 length c*tau)}. Keys: ``(kind, point)`` for the four flat-sea kinds (kinds 1-3 only with
        ``sea_paths: traced``: every bounce on the sea), ``(SCENE_KIND, point, in surface, out surface)`` for a
        path with a bounce on another shape, a surface being (object id, plane group) or (-1, -1) for no bounce.

        Every leg of a max_depth <= 3 monostatic path has at most one specular bounce; a bounce at vertex v is
        replaced by the mirror image of the radar in the plane of the face it hit (float64 from the mesh; the
        bisector of the two legs at v where the face is unknown), so a leg's length is |P - V| exactly, in float64,
        for the current or any nearby position P of the point. A duplicate key (never seen) keeps the first.
        """
        n = len(self.scat)
        rp = np.asarray(self.radar.position, np.float64)
        inter, prim, vert = sol["inter"], sol["prim"], sol["vert"]
        obj = sol.get("obj")
        D, K = inter.shape
        if obj is None:  # (older callers) every bounce on the sea
            obj = np.full((D, K), self.sea_id, np.int64)
        sens = inter == SENSING
        ds = np.argmax(sens, axis=0)
        depth = np.count_nonzero(inter, axis=0)
        ok = (sens.sum(axis=0) == 1) & np.all((inter == 0) | (inter == SPECULAR) | sens, axis=0)
        ok &= (ds <= 1) & (depth - ds - 1 <= 1)
        valid = sol.get("valid", np.ones(K, bool)) & ok
        idx = prim[ds, np.arange(K)].astype(np.int64)
        valid &= (idx >= 0) & (idx < n)
        k = np.nonzero(valid)[0]
        ds, idx, depth = ds[k], idx[k], depth[k]
        P = pts[idx]
        before = ds == 1  # a bounce before the sensing event (vertex 0)
        after = depth > ds + 1  # a bounce after it (vertex ds + 1)
        va_i = np.minimum(ds + 1, D - 1)

        def image(v, o, f):
            """Mirror images of the radar [m, 3] for bounces at vertices v [m, 3] on object o [m], face f [m]."""
            a = rp[None, :] - v
            b = P - v
            nrm = a / np.linalg.norm(a, axis=1, keepdims=True) + b / np.linalg.norm(b, axis=1, keepdims=True)
            nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
            dist = np.einsum("mi,mi->m", a, nrm)
            for oid, (fn, fd, _) in self.planes.items():
                m = (o == oid) & (f >= 0) & (f < len(fd))
                if m.any():
                    nrm[m] = fn[f[m]]
                    dist[m] = rp @ fn[f[m]].T - fd[f[m]]
            return rp[None, :] - 2 * dist[:, None] * nrm

        def surface(o, f):
            pl = self.planes.get(int(o))
            return (int(o), int(pl[2][f]) if pl is not None and 0 <= f < len(pl[2]) else int(f))

        o_in, f_in = obj[0, k], prim[0, k].astype(np.int64)
        o_out, f_out = obj[va_i, k], prim[va_i, k].astype(np.int64)
        vin = np.repeat(rp[None, :], k.size, axis=0)
        vout = vin.copy()
        if before.any():
            vin[before] = image(vert[0, k], o_in, f_in)[before]
        if after.any():
            vout[after] = image(vert[va_i, k], o_out, f_out)[after]
        out = {}
        a_all, tau = sol["a"], sol["tau"]
        for m in range(k.size):
            on_sea = (not before[m] or o_in[m] == self.sea_id) and (not after[m] or o_out[m] == self.sea_id)
            if on_sea:
                kind = int(before[m]) + 2 * int(after[m])
                if kind and self.sea_analytic:
                    continue  # the analytic flat sea gives these
                key = (kind, int(idx[m]))
            else:
                key = (SCENE_KIND, int(idx[m]), surface(o_in[m], f_in[m]) if before[m] else (-1, -1),
                       surface(o_out[m], f_out[m]) if after[m] else (-1, -1))
            if key not in out:
                out[key] = (a_all[k[m]] * self.sqrt_rcs[idx[m]], vin[m], vout[m], float(tau[k[m]]) * C0)
        return out

    def trace_plan(self, pos, ref, R):
        """Which pulses of a block to trace [P] bool (:func:`shipsim.backends.retrace.trace_plan`)."""
        from ..backends.retrace import RetracePolicy, trace_plan, visibility_classes

        pol = self.policy
        if self.length_mode == "float32":  # Sionna's own lengths exist only where traced
            pol = RetracePolicy("every")
        cls = None
        if pol.mode == "adaptive":
            cls = visibility_classes(pos, ref, R, self.radar.position, self.box_centre, self.half_extents,
                                     pol.margin)
            if self.sea_analytic and not self.extra:  # no traced sea paths: the box class does not matter
                cls = np.where(cls == 1, 2, cls)
        return trace_plan(pol, ref, R, cls)

    def sea_visibility(self, pos):
        """Whether the flat-sea legs of every point are clear of the scene's other shapes (walls, other ships;
        not the target's own hull, as Sionna's line of sight): (point-radar [P, N] bool, radar-sea-point [P, N]
        bool), from Mitsuba ray casts along the legs radar -> specular sea point -> point and point -> radar."""
        npul, n = pos.shape[:2]
        if self._occluders is None:
            one = np.ones((npul, n), bool)
            return one, one
        t0 = time.perf_counter()
        mi = self.mi
        rp = np.asarray(self.radar.position, np.float64)
        img = rp * np.array([1.0, 1.0, -1.0])
        z = pos[..., 2]
        f = np.clip(z / np.maximum(z + rp[2], 1e-9), 0.0, 1.0)
        S = pos + (img - pos) * f[..., None]  # the specular point on z = 0
        P = pos.reshape(-1, 3)
        S = S.reshape(-1, 3)
        R0 = np.broadcast_to(rp, P.shape)
        orig = np.concatenate([P, R0, S])
        end = np.concatenate([R0, S, P])
        d = end - orig
        ln = np.linalg.norm(d, axis=1)
        d = d / np.maximum(ln, 1e-12)[:, None]
        ray = mi.Ray3f(mi.Point3f(np.ascontiguousarray(orig.T, np.float32)),
                       mi.Vector3f(np.ascontiguousarray(d.T, np.float32)))
        ray.maxt = mi.Float(np.ascontiguousarray(ln, np.float32))
        hit = np.asarray(self._occluders.ray_test(ray), bool).reshape(3, npul, n)
        self.stats["rays"] += int(orig.shape[0])
        self.stats["cast_s"] += time.perf_counter() - t0
        return ~hit[0], ~(hit[1] | hit[2])

    def paths(self, block):
        """Paths of a :class:`shipsim.backends.base.PoseBlock` (see the class docstring)."""
        return self(block.t, block.positions, block.velocities, block.reference, block.rotation)

    def __call__(self, t, pos, vel, ref, R):
        npul, n = pos.shape[0], pos.shape[1]
        plan = self.trace_plan(pos, ref, R)
        traced = np.nonzero(plan)[0]
        rows = {}
        for p in traced:
            t0 = time.perf_counter()
            self.set_pose(ref[p], R[p], pos[p])
            t1 = time.perf_counter()
            sol = self.solve()
            t2 = time.perf_counter()
            rows[p] = self._row(sol, pos[p])
            self.stats["pose_s"] += t1 - t0
            self.stats["solve_s"] += t2 - t1
            self.stats["extract_s"] += time.perf_counter() - t2
            self.stats["solves"] += 1
            if self.on_progress is not None:
                self.on_progress(int(p) + 1)
        t3 = time.perf_counter()
        # the block's columns: the four flat-sea kinds of every point, then every other surface path any trace saw
        extra = sorted({key for r in rows.values() for key in r if key[0] == SCENE_KIND})
        keys = [(kd, i) for kd in range(4) for i in range(n)] + extra
        col_of = {key: c for c, key in enumerate(keys)}
        ncol = len(keys)
        colscat = np.array([key[1] for key in keys], np.int64)
        colkind = np.array([key[0] for key in keys], np.int64)
        rp = np.asarray(self.radar.position, np.float64)
        T = traced.size
        GT = np.zeros((T, ncol), complex)
        VINT = np.broadcast_to(rp, (T, ncol, 3)).copy()
        VOUTT = VINT.copy()
        L32T = np.zeros((T, ncol))
        for it, p in enumerate(traced):
            for key, (g_, vi, vo, l32) in rows[p].items():
                c = col_of[key]
                GT[it, c], VINT[it, c], VOUTT[it, c], L32T[it, c] = g_, vi, vo, l32
        # every pulse: the bracketing traces' gains interpolated linearly, lengths and Doppler from the previous
        # trace's virtual sources and the pulse's own float64 point positions
        j = np.searchsorted(traced, np.arange(npul), side="right") - 1
        a = traced[np.clip(j, 0, traced.size - 1)]
        b = traced[np.clip(j + 1, 0, traced.size - 1)]
        b = np.where(a == np.arange(npul), a, b)
        w = np.where(b > a, (np.arange(npul) - a) / np.maximum(b - a, 1), 0.0)
        ia = np.searchsorted(traced, a)
        ib = np.searchsorted(traced, b)
        ga, gb = GT[ia], GT[ib]
        # a path seen by either bracketing trace exists in between (unless its point is under water, below);
        # geometry from whichever trace saw it, the previous one first
        both = (ga != 0) & (gb != 0)
        g = np.where(both, (1 - w[:, None]) * ga + w[:, None] * gb, np.where(ga != 0, ga, gb))
        use_b = (ga == 0) & (gb != 0)
        vin = np.where(use_b[..., None], VINT[ib], VINT[ia])
        vout = np.where(use_b[..., None], VOUTT[ib], VOUTT[ia])
        PC = pos[:, colscat]  # [P, C, 3]
        VC = vel[:, colscat]
        din = PC - vin
        dout = PC - vout
        rin = np.linalg.norm(din, axis=2)
        rout = np.linalg.norm(dout, axis=2)
        L = np.where(use_b, L32T[ib], L32T[ia]) if self.length_mode == "float32" else rin + rout
        Dp = -np.einsum("pmi,pmi->pm", din / rin[..., None] + dout / rout[..., None], VC) / self.wavelength
        G = g
        if self.sea_analytic:  # the flat-sea columns: the image method's geometry and gains, legs ray-cast
            from ..backends.image_method import image_method_paths

            im = image_method_paths(t, pos, vel, self.scat.rcs, rp, self.wavelength, self.eps,
                                    self.sea.polarization)
            vis_d, vis_s = self.sea_visibility(pos)
            sl = slice(n, 4 * n)
            mask = np.concatenate([vis_d & vis_s, vis_d & vis_s, vis_s], axis=1)
            G[:, sl] = np.where(mask, im.gain[:, sl], 0.0)
            L[:, sl] = im.length[:, sl]
            Dp[:, sl] = im.doppler[:, sl]
            img = rp * np.array([1.0, 1.0, -1.0])
            for kd, (si, so) in {1: (img, rp), 2: (rp, img), 3: (img, img)}.items():
                vin[:, kd * n:(kd + 1) * n] = si
                vout[:, kd * n:(kd + 1) * n] = so
        # the aspect lobe and the below-sea mask are applied by shipsim.backends.base.apply_rules
        Dp[G == 0] = np.nan
        self.stats["fill_s"] = self.stats.get("fill_s", 0.0) + time.perf_counter() - t3
        self.last_columns = keys
        return PathTable(np.asarray(t), L, G, Dp, colscat, colkind,
                         info={"traced": int(traced.size), "scene_paths": len(extra)}, source_in=vin,
                         source_out=vout)
