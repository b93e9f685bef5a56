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
table, lowered here to 2^14 (with no missing paths in the validation tests).
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from ..constants import C0
from ..errors import ConfigError, ShipsimError
from ..paths import PathTable
from .llvm import init_mitsuba

SENSING, SPECULAR = 16, 1
KIND_OF = {(SENSING,): 0, (SPECULAR, SENSING): 1, (SENSING, SPECULAR): 2, (SPECULAR, SENSING, SPECULAR): 3}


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


class SionnaBackend:
    """Sionna RT backend: :meth:`paths` gives 4 columns per scatterer (kind-major: column = kind * N + scatterer;
    kinds as :data:`shipsim.paths.PATH_KINDS`).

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
    #: optional callable(pulses traced so far in the block): progress within a block (traces are slow)
    on_progress = None

    def __init__(self, context, spec_count_size=2**14, exclusion_pad=0.25, retrace=None):
        from ..backends.retrace import RetracePolicy
        from ..config import Sionna

        sc = context.options if context.options is not None else Sionna()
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
        self.max_depth = 3 if self.reflect else 1
        SBCandidateGenerator.MIN_SPEC_COUNT_SIZE = int(spec_count_size)
        xml, hull_ply = scene_files(context.scene, context.hull_mesh)
        self.hull_body, _ = read_mesh(hull_ply)
        scene = load_scene(str(xml), merge_shapes=False)
        scene.frequency = radar.carrier
        drop = ["ship"] + ([] if self.reflect else ["sea"])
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
            if scene.get("sea") is None:
                raise ShipsimError(f"{xml}: the scene has no shape 'sea' (id mesh-sea) for sea.reflect: true")
            scene.get("sea").radio_material = mat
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
        self.stats = {"solves": 0, "solve_s": 0.0, "pose_s": 0.0, "extract_s": 0.0}

    def set_frequency(self, frequency):
        """Change the carrier [Hz] and update the frequency-dependent materials. (Sionna RT 2.2's
        ``Scene.frequency`` setter raises once a SensingTarget is in the scene: its AbsorberRadioMaterial has no
        ``frequency_update``.)"""
        self.scene._frequency = self.mi.Float(float(frequency))
        for mat in self.scene.radio_materials.values():
            if hasattr(mat, "frequency_update"):
                mat.frequency_update()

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
               "vert": np.asarray(paths.vertices.numpy(), dtype=np.float64).reshape(self.max_depth, -1, 3)}
        if "valid" in dir(paths):
            out["valid"] = np.asarray(paths.valid.numpy()).reshape(-1).astype(bool)
        return out

    # -- one pulse -> path table row ----------------------------------------------------------------------
    def _row(self, sol, pts):
        """One traced pose -> per column (kind * N + scatterer): complex gain [4N], virtual sources of the in- and
        out-legs [4N, 3] and Sionna's float32 length c*tau [4N] (0 gain where absent).

        Every leg of a max_depth <= 3 monostatic path has at most one specular bounce; a bounce at vertex v on a
        plane is replaced by the mirror image of the radar in that plane (normal = bisector of the two legs at v),
        so a leg's length is |P - V| exactly, in float64, for the current or any nearby position P of the point.
        """
        n = len(self.scat)
        ncol = 4 * n
        rp = np.asarray(self.radar.position, np.float64)
        inter, prim, vert = sol["inter"], sol["prim"], sol["vert"]
        D, K = inter.shape
        pad = np.zeros((3, K), dtype=np.int64)
        pad[:D] = inter
        code = pad[0] + 32 * pad[1] + 1024 * pad[2]
        kind = np.full(K, -1)
        for seq, kd in KIND_OF.items():
            c = sum(v * 32**j for j, v in enumerate(seq))
            kind[code == c] = kd
        valid = sol.get("valid", np.ones(K, bool)) & (kind >= 0)
        ds = np.argmax(inter == SENSING, axis=0)
        idx = prim[ds, np.arange(K)].astype(np.int64)
        valid &= (idx >= 0) & (idx < n)
        k = np.nonzero(valid)[0]
        kind, ds, idx = kind[k], ds[k], idx[k]
        P = pts[idx]

        def mirror(v):
            a = rp[None, :] - v
            b = P - v
            nrm = a / np.linalg.norm(a, axis=1, keepdims=True) + b / np.linalg.norm(b, axis=1, keepdims=True)
            nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
            return rp[None, :] - 2 * np.einsum("mi,mi->m", a, nrm)[:, None] * nrm

        vin = np.repeat(rp[None, :], k.size, axis=0)
        vout = vin.copy()
        before = ds == 1  # a bounce before the sensing event (vertex 0)
        if before.any():
            vin[before] = mirror(vert[0, k])[before]
        after_depth = np.where(ds == 0, 1, 2)  # index of the vertex after the sensing event
        depth = np.count_nonzero(inter[:, k], axis=0)
        after = depth > ds + 1
        if after.any():
            va = vert[np.minimum(after_depth, D - 1), k]
            vout[after] = mirror(va)[after]
        col = kind * n + idx
        first = np.unique(col, return_index=True)[1]  # a duplicate (never seen) keeps the first
        gain = np.zeros(ncol, complex)
        VIN = np.repeat(rp[None, :], ncol, axis=0)
        VOUT = VIN.copy()
        L32 = np.zeros(ncol)
        c_ = col[first]
        gain[c_] = sol["a"][k[first]] * self.sqrt_rcs[idx[first]]
        VIN[c_] = vin[first]
        VOUT[c_] = vout[first]
        L32[c_] = sol["tau"][k[first]].astype(np.float64) * C0
        return gain, VIN, VOUT, L32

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
        return trace_plan(pol, ref, R, cls)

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
        # every pulse: the bracketing traces' gains interpolated linearly, lengths and Doppler from the previous
        # trace's virtual sources and the pulse's own float64 point positions
        j = np.searchsorted(traced, np.arange(npul), side="right") - 1
        a = traced[np.clip(j, 0, traced.size - 1)]
        b = traced[np.clip(j + 1, 0, traced.size - 1)]
        b = np.where(a == np.arange(npul), a, b)
        w = np.where(b > a, (np.arange(npul) - a) / np.maximum(b - a, 1), 0.0)
        # gather the bracketing traces' rows for all pulses at once: [P, 4N] and [P, 4N, 3]
        order = {p: i for i, p in enumerate(traced)}
        GT = np.stack([rows[p][0] for p in traced])
        VINT = np.stack([rows[p][1] for p in traced])
        VOUTT = np.stack([rows[p][2] for p in traced])
        L32T = np.stack([rows[p][3] for p in traced])
        ia = np.array([order[x] for x in a])
        ib = np.array([order[x] for x in b])
        ga, gb = GT[ia], GT[ib]
        # a path seen by either bracketing trace exists in between (unless its point is under water, below);
        # geometry from whichever trace saw it, the previous one first
        both = (ga != 0) & (gb != 0)
        g = np.where(both, (1 - w[:, None]) * ga + w[:, None] * gb, np.where(ga != 0, ga, gb))
        use_b = (ga == 0) & (gb != 0)
        vin = np.where(use_b[..., None], VINT[ib], VINT[ia])
        vout = np.where(use_b[..., None], VOUTT[ib], VOUTT[ia])
        P4 = np.concatenate([pos] * 4, axis=1)  # [P, 4N, 3]
        V4 = np.concatenate([vel] * 4, axis=1)
        din = P4 - vin
        dout = P4 - vout
        rin = np.linalg.norm(din, axis=2)
        rout = np.linalg.norm(dout, axis=2)
        L = np.where(use_b, L32T[ib], L32T[ia]) if self.length_mode == "float32" else rin + rout
        Dp = -np.einsum("pmi,pmi->pm", din / rin[..., None] + dout / rout[..., None], V4) / self.radar.wavelength
        # the aspect lobe and the below-sea mask are applied by shipsim.backends.base.apply_rules
        G = g
        Dp[G == 0] = np.nan
        self.stats["fill_s"] = self.stats.get("fill_s", 0.0) + time.perf_counter() - t3
        kinds = np.repeat(np.arange(4), n)
        return PathTable(np.asarray(t), L, G, Dp, np.tile(np.arange(n), 4), kinds,
                         info={"traced": int(traced.size)}, source_in=vin, source_out=vout)
