"""Loading the Sionna scene of a run: the scene file, the sea-water material, the radar, the posed sensing target,
the planes of the static shapes and the Mitsuba scene of the shapes that can hide a flat-sea leg.

Facts used (Sionna RT 2.2.0): ``SBCandidateGenerator.MIN_SPEC_COUNT_SIZE`` (1e6) sizes a per-source hash table,
lowered here to :data:`SPEC_COUNT_SIZE` (with no missing paths in the validation tests); ``SceneObject.object_id``
differs between loads (``merge_shapes=False`` keeps one object per shape); the target's own hull never shadows its
own points (its exclusion box, widened by :data:`EXCLUSION_PAD_M`), but does shadow the legs of paths that bounce
on another shape (a wall). Sionna and Mitsuba are imported inside :func:`load` only.
"""

from __future__ import annotations

import warnings

import numpy as np

from ...constants import C0
from ...errors import ShipsimError

#: size of Sionna's per-source specular-candidate hash table (``SBCandidateGenerator.MIN_SPEC_COUNT_SIZE``) [-]
SPEC_COUNT_SIZE = 2**14
#: float32 margin [m] added to the target's exclusion box: points on the hull's faces stay inside it
EXCLUSION_PAD_M = 0.25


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


class SceneState:
    """A loaded Sionna scene (:func:`load`) and what the backend keeps of it.

    ``mi``, ``dr``: the Mitsuba and Dr.Jit modules; ``scene``: Sionna's Scene (without the scene file's ship
    shape; with the sea only when Sionna traces a sea bounce); ``target``: the posed sensing target (the hull,
    its points); ``params``, ``key``: the Mitsuba scene parameters and the key of the target's vertex positions;
    ``solver``: Sionna's RCSSolver; ``hull_body`` [V, 3] [m]: the hull's float64 body-frame vertices;
    ``box_centre`` [3] [m] and ``half_extents`` [3] [m]: the target's body-frame exclusion box (padded);
    ``extra``: names of the shapes besides the ship and the sea (their bounces are traced); ``sea_analytic``:
    the flat-sea paths are computed analytically; ``max_depth``: Sionna's trace depth (1 or 3);
    ``samples_per_sp``: samples per scattering point; ``sea_material``: the sea's radio material (None without
    ``sea.reflect``) and ``sea_update(frequency [Hz]) -> (eps', sigma [S/m])`` (None for an explicit sea);
    ``shape_name`` {object id: name} and ``planes`` {object id: :func:`face_planes`} of the static shapes;
    ``sea_id``: the sea's object id (-1 when absent); ``occluders``: a Mitsuba scene of ``extra``
    (:func:`shipsim.rt.mesh.ray_scene`) when the flat sea is analytic and there are such shapes, else None."""

    sea_material = None
    sea_update = None
    occluders = None


def load(context, options):
    """Load the scene of ``context`` (:class:`shipsim.backends.base.BackendContext`) with the backend's
    ``options`` (:class:`shipsim.config.Sionna`): a :class:`SceneState`."""
    from ...rt.llvm import init_mitsuba
    from ...rt.scenefile import scene_files

    st = SceneState()
    radar, scatterers, sea = context.radar, context.scatterers, context.sea
    reflect = bool(sea.reflect)
    st.samples_per_sp = int(options.samples_per_sp)
    st.mi = mi = init_mitsuba()
    import drjit as dr
    from sionna.rt import PlanarArray, RadioMaterial, Receiver, Transmitter, load_scene
    from sionna.rt.path_solvers.sb_candidate_generator import SBCandidateGenerator
    from sionna.rt.rcs import ConstantCPM, ConstantRCS, RCSSolver, ScatteringModel, SensingTarget

    from ...sea.water import effective_conductivity, seawater_permittivity
    from ...ship.mesh import read_mesh

    st.dr = dr
    SBCandidateGenerator.MIN_SPEC_COUNT_SIZE = int(SPEC_COUNT_SIZE)
    xml, hull_ply = scene_files(context.scene, context.hull_mesh)
    st.hull_body, _ = read_mesh(hull_ply)
    scene = load_scene(str(xml), merge_shapes=False)
    scene.frequency = radar.carrier
    st.extra = sorted(n for n in scene.objects if n not in ("ship", "sea"))
    st.sea_analytic = reflect and getattr(options, "sea_paths", "analytic") == "analytic"
    if st.sea_analytic and scene.get("sea") is not None:
        zs = np.asarray(mi.traverse(scene.get("sea").mi_mesh)["vertex_positions"], np.float64)[2::3]
        if zs.size and np.max(np.abs(zs)) > 1e-3:
            warnings.warn(f"{xml}: the sea shape is not the plane z = 0 (|z| up to {np.max(np.abs(zs)):.3g} m): "
                          "sionna.sea_paths: traced is used", stacklevel=3)
            st.sea_analytic = False
    # Sionna traces what the analytic flat sea cannot give: line of sight, and the bounces on other shapes
    st.max_depth = 3 if (st.extra or (reflect and not st.sea_analytic)) else 1
    # with max_depth 1 the sea would only hide points below it (apply_rules does that), and points within float32
    # rounding of the water line (Sionna's line of sight would flicker there): it is left out
    keep_sea = reflect and (not st.sea_analytic or bool(st.extra))
    drop = ["ship"] + ([] if keep_sea else ["sea"])
    if reflect and scene.get("sea") is None:
        raise ShipsimError(f"{xml}: the scene has no shape 'sea' (id mesh-sea) for sea.reflect: true")
    scene.remove([n for n in drop if scene.get(n) is not None])
    if reflect:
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
            st.sea_update = update
        if keep_sea:
            scene.get("sea").radio_material = mat
        elif st.sea_update is not None:  # outside the scene: its values set here and in set_frequency
            mat.relative_permittivity, mat.conductivity = st.sea_update(radar.carrier)
        st.sea_material = mat
    arr = PlanarArray(num_rows=1, num_cols=1, pattern="iso", polarization=sea.polarization)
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
        itself: the reference point plus the rotated body-box centre, as an opaque value
        (:func:`shipsim.backends.sionna.pose.set_pose`)."""

        @property
        def position(self):
            pc = getattr(self, "_shipsim_centre", None)
            return pc if pc is not None else SensingTarget.position.fget(self)

        @position.setter
        def position(self, value):
            SensingTarget.position.fset(self, value)

    st.target = PosedTarget(name="ship", scattering_model=model, fname=str(hull_ply))
    bb = st.target._lcs_bbox
    st.box_centre = 0.5 * (np.array([bb.min.x, bb.min.y, bb.min.z], float).ravel()
                           + np.array([bb.max.x, bb.max.y, bb.max.z], float).ravel())
    pad = float(EXCLUSION_PAD_M)
    st.target._lcs_bbox = mi.BoundingBox3f(bb.min - pad, bb.max + pad)
    st.half_extents = 0.5 * (np.array([bb.max.x, bb.max.y, bb.max.z], float).ravel()
                             - np.array([bb.min.x, bb.min.y, bb.min.z], float).ravel()) + pad
    scene.add(st.target)
    st.scene = scene
    st.params = scene.mi_scene_params
    st.key = st.target.mi_mesh.id() + ".vertex_positions"
    if st.key not in st.params:
        raise ShipsimError(f"sionna: scene parameter {st.key!r} not found")
    st.solver = RCSSolver()
    # static shapes (everything but the target): names and the planes of their faces, by object id
    st.shape_name, st.planes = {}, {}
    for name, obj in scene.objects.items():
        if name == "ship":
            continue
        prm = mi.traverse(obj.mi_mesh)
        V = np.asarray(prm["vertex_positions"], np.float64).reshape(-1, 3)
        F = np.asarray(prm["faces"], np.int64).reshape(-1, 3)
        oid = int(obj.object_id)
        st.shape_name[oid] = name
        st.planes[oid] = face_planes(V, F)
    st.sea_id = next((o for o, nm in st.shape_name.items() if nm == "sea"), -1)
    if st.sea_analytic and st.extra:  # a Mitsuba scene of the shapes that can hide a sea leg
        from ...rt.mesh import ray_scene

        shapes = {}
        for name in st.extra:
            prm = mi.traverse(scene.get(name).mi_mesh)
            shapes[name] = (np.asarray(prm["vertex_positions"], np.float32).reshape(-1, 3),
                            np.asarray(prm["faces"], np.uint32).reshape(-1, 3))
        st.occluders = ray_scene(shapes)
    return st


def set_frequency(st, frequency):
    """Change the carrier of the loaded scene ``st`` to ``frequency`` [Hz] and update its frequency-dependent
    materials. (Sionna RT 2.2's ``Scene.frequency`` setter raises once a SensingTarget is in the scene: its
    AbsorberRadioMaterial has no ``frequency_update``.) Returns the wavelength [m]."""
    st.scene._frequency = st.mi.Float(float(frequency))
    for mat in st.scene.radio_materials.values():
        if hasattr(mat, "frequency_update"):
            mat.frequency_update()
    mat = st.sea_material
    if mat is not None and st.sea_update is not None and mat.scene is None:
        mat.relative_permittivity, mat.conductivity = st.sea_update(float(frequency))
    return C0 / float(frequency)
