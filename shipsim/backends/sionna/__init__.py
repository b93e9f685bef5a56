"""``backend: sionna``: the Mitsuba scene re-posed on every pulse, paths from ``sionna.rt.rcs.RCSSolver``.

Per traced pulse the hull and its scattering points are re-posed (:mod:`.pose`) in the scene loaded once per run
(:mod:`.scene`); Sionna decides which paths exist and gives their amplitudes (spreading, sea-water Fresnel
reflection, polarisation), and each path becomes a column (:mod:`.decode`). The path **lengths** are rebuilt in
float64 from the interaction vertices with the exact scatterer positions (``length_mode='float64'``, default),
because Sionna's float32 delays carry phase noise of the order of the micro-Doppler phase step at km ranges;
``length_mode='float32'`` keeps Sionna's own c*tau (for the accuracy benchmark). The block's table, with
interpolation between traces, is :mod:`.assemble`.

Flat-sea paths (``sionna.sea_paths: analytic``, the default): for every point the specular point on the plane
z = 0 is computed analytically (the image method's geometry and sea-water Fresnel gains) and the legs radar-sea,
sea-point and point-radar are tested by Mitsuba ray casts against the scene's shapes other than the ship and the
sea, on every pulse. Sionna then traces only what the flat sea cannot give (line of sight, and every path with a
bounce on another shape). ``traced`` keeps Sionna's sampled search for the sea paths too (which misses some paths
of points near the water, docs/models.md).

Importing this package imports neither Sionna nor Mitsuba nor Dr.Jit; building the backend does.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ...config import Sionna as SionnaOptions
from ..base import Backend
from .decode import SCENE_KIND

__all__ = ["SionnaBackend", "SCENE_KIND"]


class SionnaBackend(Backend):
    """Sionna RT backend: :meth:`paths` gives 4 columns per scatterer (kind-major: column = kind * N + scatterer;
    kinds as :data:`shipsim.paths.PATH_KINDS`), then one column (kind :data:`SCENE_KIND`) per path with a bounce
    on a scene shape other than the sea that a trace of the block found (:mod:`shipsim.backends.sionna.decode`).

    Re-tracing (``context.options``: :class:`shipsim.config.Sionna`; the schedule is
    :func:`shipsim.backends.retrace.trace_plan`): ``every`` traces every pulse; ``fixed`` every ``retrace_every``
    pulses; ``adaptive`` (default) traces again when the pose has turned by more than ``retrace_angle_deg`` or
    moved by more than ``retrace_translation_m`` since the last trace, when the set of visible paths may have
    changed (a scatterer crossed the sea surface, or its flat-sea reflection point moved into or out of the
    target's exclusion box, widened by ``retrace_box_margin_m``), or after ``retrace_max_pulses``. Between traces
    the path set and gains come from the bracketing traces (gains interpolated linearly) and every pulse's lengths
    and Doppler are exact float64 values from its own scatterer positions and the traced virtual sources.

    ``stats``: solves, rays cast and the seconds in posing, solving, decoding, casting and assembling.
    """

    name = "sionna"
    description = "Sionna RT ray tracing of a Mitsuba scene (the ship, the sea and any further shapes), re-posed every pulse"
    options_model = SionnaOptions
    requires = ("sionna.rt", "mitsuba", "drjit")
    progress_within_blocks = True

    @classmethod
    def check(cls, context):
        """Plan-time checks (``shipsim validate``), before Mitsuba sees the scene: the scene file and every file it
        names (:func:`shipsim.rt.scenefile.check_scene`: under the scene's folder, well-formed UTF-8 XML without
        entities or XInclude, meshes within their limits, the sea shape present for ``sea.reflect``)."""
        from ...rt.scenefile import check_scene, scene_files

        xml, hull = scene_files(context.scene, context.hull_mesh)
        check_scene(xml, sea_reflect=bool(context.sea.reflect), hull_mesh=hull)

    def set_progress(self, callback):
        self._on_progress = callback

    def __init__(self, context):
        from ..retrace import RetracePolicy
        from .scene import load

        super().__init__(context)
        sc = context.options if context.options is not None else SionnaOptions()
        self._policy = RetracePolicy(sc.retrace, sc.retrace_every, math.radians(sc.retrace_angle_deg),
                                     sc.retrace_translation_m, sc.retrace_max_pulses, sc.retrace_box_margin_m)
        self._on_progress = None
        self._radar = context.radar
        self._scat = context.scatterers
        self._sea = context.sea
        self._length_mode = sc.length_mode
        self._wavelength = float(context.radar.wavelength)
        self._eps = complex(context.sea.permittivity)
        #: the loaded scene (:class:`shipsim.backends.sionna.scene.SceneState`)
        self._state = load(context, sc)
        self._sqrt_rcs = np.sqrt(context.scatterers.rcs)
        self.stats = {"solves": 0, "solve_s": 0.0, "pose_s": 0.0, "extract_s": 0.0, "rays": 0, "cast_s": 0.0}
        #: the keys of the last block's columns (diagnostics): (kind, point) or (4, point, in surface, out surface)
        self._columns = []

    def _set_frequency(self, frequency):
        """Change the carrier [Hz]: the scene's frequency-dependent materials, the wavelength and the sea's
        permittivity."""
        from .scene import set_frequency

        self._wavelength = set_frequency(self._state, frequency)
        self._eps = complex(self._sea.permittivity_at(frequency))

    def _trace_plan(self, pos, ref, R):
        """Which pulses of a block to trace [P] bool (:func:`shipsim.backends.retrace.trace_plan`)."""
        from ..retrace import RetracePolicy, trace_plan, visibility_classes

        st = self._state
        pol = self._policy
        if self._length_mode == "float32":  # Sionna's own lengths exist only where traced
            pol = RetracePolicy("every")
        cls = None
        if pol.mode == "adaptive":
            cls = visibility_classes(pos, ref, R, self._radar.position, st.box_centre, st.half_extents,
                                     pol.margin)
            if st.sea_analytic and not st.extra:  # no traced sea paths: the box class does not matter
                cls = np.where(cls == 1, 2, cls)
        return trace_plan(pol, ref, R, cls)

    def paths(self, block):
        """Paths of a :class:`shipsim.backends.base.PoseBlock` [P pulses]: a :class:`shipsim.paths.PathTable`
        [P, 4 N + scene paths] (class docstring), gains without the aspect lobe and the below-sea mask."""
        from .assemble import assemble, sea_legs_clear
        from .decode import columns, trace
        from .pose import set_pose

        t, pos, vel, ref, R = block.t, block.positions, block.velocities, block.reference, block.rotation
        st = self._state
        rp = np.asarray(self._radar.position, np.float64)
        plan = self._trace_plan(pos, ref, R)
        traced = np.nonzero(plan)[0]
        rows = {}
        for p in traced:
            t0 = time.perf_counter()
            set_pose(st, ref[p], R[p], pos[p])
            t1 = time.perf_counter()
            sol = trace(st)
            t2 = time.perf_counter()
            rows[p] = columns(sol, pos[p], rp, self._sqrt_rcs, st.planes, st.sea_id, st.sea_analytic)
            self.stats["pose_s"] += t1 - t0
            self.stats["solve_s"] += t2 - t1
            self.stats["extract_s"] += time.perf_counter() - t2
            self.stats["solves"] += 1
            if self._on_progress is not None:
                self._on_progress(int(p) + 1)
        t3 = time.perf_counter()
        flat_sea = None
        if st.sea_analytic:
            from ..image_method import image_method_paths

            im = image_method_paths(t, pos, vel, self._scat.rcs, rp, self._wavelength, self._eps,
                                    self._sea.polarization)
            t4 = time.perf_counter()
            vis_d, vis_s, rays = sea_legs_clear(st.occluders, rp, pos)
            if rays:
                self.stats["rays"] += rays
                self.stats["cast_s"] += time.perf_counter() - t4
            flat_sea = (im, vis_d, vis_s)
        pt, self._columns = assemble(t, pos, vel, traced, rows, rp, self._wavelength, self._length_mode, flat_sea)
        self.stats["fill_s"] = self.stats.get("fill_s", 0.0) + time.perf_counter() - t3
        return pt
