"""RAOs by the boundary-element method (BEM), with Capytaine (Apache-2.0, https://github.com/capytaine/capytaine).

Capytaine is imported only inside the functions that solve (``pip install "shipsim[bem]"``); the geometry,
hydrostatics, the table writer and the cache key need numpy and scipy only.

Pipeline (all in shipsim's body frame: x forward, y port, z up, calm waterline z = 0; docs/conventions.md):

1. **Wetted hull** (:func:`wetted_hull`): the triangle mesh (closed above + below water, or already open at the
   waterline) is clipped at z = 0 (Sutherland-Hodgman per triangle) and refined so that no panel is much larger
   than ``max_panel_size``. Default panel rule: ``max_panel_size = lambda_min / 6`` with
   ``lambda_min = 2 pi g / omega_max^2`` the shortest wavelength solved (:func:`panel_size_rule`); Capytaine's own
   check (8 panel radii per wavelength) is then met too. Planar groups of long triangles are remeshed by a
   Delaunay triangulation of their edges sampled at that spacing plus an equilateral lattice inside, so the thin
   slivers of a box mesh (39 m x 1.9 m side triangles) become near-equilateral panels. A port/starboard
   symmetric hull is solved on its half with Capytaine's ``ReflectionSymmetricMesh`` (half the cost).
2. **Hydrostatics and mass** (:func:`hydrostatics`, numpy, independent of Capytaine): displaced volume,
   centre of buoyancy and waterplane moments by the divergence theorem over the wetted panels (exact for a
   polyhedral hull), the 6x6 hydrostatic stiffness about the reference point (the origin), and the 6x6 rigid-body
   mass matrix about the origin. Mass = rho V (free floating) unless a displacement is given; the centre of gravity
   lies above the centre of buoyancy (x_G = x_B, y_G = y_B); its height from KG, or from GM (default: the
   particulars' GM), GM_T = C44 / (m g). Radii of gyration about G, defaults (``DEFAULT_RADII``):
   k_xx = 0.40 B (the value ShipParticulars uses for its roll period, within 0.30-0.40 B of Journée & Massie,
   Offshore Hydromechanics, TU Delft 2001, ch. 6 / ITTC 7.5-02-07-02.1), k_yy = k_zz = 0.25 L (same sources;
   ClosedFormRAO's yaw inertia uses 0.25 L too).
3. **BEM** (:func:`solve_bem`): Capytaine's Delhommeau Green function, 6 radiation problems per frequency (plus
   the omega = 0 and omega = inf limits), one diffraction problem per heading; an internal lid at
   z_lid < 0 (``lowest_lid_position``) removes the irregular frequencies (the LCU box has its first at about
   2.4 rad/s). Excitation = Froude-Krylov + diffraction.
4. **Motion equations** (:func:`raos_from_bem`), in Capytaine's exp(-i omega t):
   ``[-w_e^2 (M + A(|w_e|)) - i w_e (B(|w_e|) + B_v) + C + C_k] X = F(w, beta)`` then ``H = conj(X)`` (shipsim's
   exp(+j omega t)). Viscous roll damping B_v (:func:`viscous_roll_damping`): an equivalent linear damping
   that brings the total roll damping at the natural roll frequency to the fraction ``roll_damping`` of critical
   (default ShipParticulars.roll_damping, 0.10 for the LCU, the same assumption as ClosedFormRAO);
   ``B_v44 = max(0, 2 zeta sqrt(C44 (I44 + A44(w_n))) - B44(w_n))``. Course and station keeping C_k, B_k: yaw
   held like ClosedFormRAO's autopilot (``yaw_period``, ``yaw_damping`` of the particulars), surge and sway by a
   soft spring of period DRIFT_PERIOD = 30 s at 0.7 of critical (without them the surge/sway/yaw responses are
   unbounded as w_e -> 0). At zero speed the springs change surge/sway by 3 % at 0.4 rad/s and by 30 % at
   0.2 rad/s. In following and quartering seas at speed, where |w_e| falls below about 0.3 rad/s, surge, sway
   and yaw are set by these assumed keeping models, not by hydrodynamics (LCU at 11 kn: surge up to 7 m/m and
   yaw 0.7 rad/m near w_e = 0; ClosedFormRAO's yaw reaches 0.5 rad/m there).
5. **Headings and signs**: chi = 0 head seas (shipsim) is Capytaine's wave_direction beta = pi - chi (beta = 0
   propagates towards +x = following seas for a ship heading +x). Capytaine's rotation dofs about the body
   axes are shipsim's (roll > 0 lowers starboard, pitch > 0 lowers the bow, yaw > 0 bow to port). A symmetric
   hull is solved for chi in [0, 180] deg; chi' = 360 deg - chi is its mirror image in y: surge, heave, pitch
   unchanged, sway, roll, yaw change sign.
6. **Forward speed**: zero-speed BEM coefficients with the dynamics at the encounter frequency
   ``w_e = w + w^2 U cos(chi) / g`` (signed; the excitation is the zero-speed one at the wave frequency, whose
   Froude-Krylov part is exact at any speed). Not modelled: the speed terms of the radiation problem (the
   Salvesen-Tuck-Faltinsen U/w_e corrections, e.g. of pitch damping) and of the diffraction problem. Good for
   Froude numbers up to about 0.2-0.3 in heave/pitch; Capytaine's own ``forward_speed`` (encounter-frequency
   Green function + m-terms) needs one solve per (frequency, heading), not used here. Beyond the solved grid
   A(w_e) and B(w_e) tend to A(inf) and 0 as (w_max / w_e)^2, and to A(0) and 0 below it.

The table (:func:`write_rao_table`) is shipsim's CSV (``load_rao_table``) with a ``speed_m_s`` column when
several speeds are given, and a provenance header of ``#`` lines. :func:`bem_table` caches it under
``$SHIPSIM_CACHE_DIR/bem`` or ``~/.cache/shipsim/bem``. ``shipsim rao --default --out TABLE`` (or ``python -m
shipsim.motion.bem``, the same command) solves the default ship's table into TABLE; run from a source checkout,
``shipsim rao --default --overwrite`` without ``--out`` regenerates the packaged LCU table
``shipsim/data/rao/lcu1610_bem.csv``. Neither ever writes into an installed package (:func:`table_destination`).

Where the code lives (this package re-exports every public name, so ``from shipsim.motion import bem`` is enough):

* :mod:`shipsim.ship.meshops` -- step 1: clipping, refinement, the symmetry test, the mesh hash (numpy, scipy);
* :mod:`shipsim.ship.hydrostatics` -- step 2, and :func:`parametric_hull` (numpy, scipy);
* :mod:`shipsim.motion.bem.solve` -- steps 3 to 6: the Capytaine body and solve, the motion equations,
  :func:`compute_raos` (the whole solve of a mesh) and the default grid ``DEFAULT_OMEGA``, ``DEFAULT_HEADINGS_DEG``;
* :mod:`shipsim.motion.bem.table` -- the CSV writer, provenance, the cache (:func:`bem_table`,
  :func:`cached_bem_table`), the packaged table (:func:`default_table`) and where a regenerated one may go.

The grid defaults and :func:`compute_raos` are read from :mod:`~shipsim.motion.bem.solve` at call time: patch them
there (``monkeypatch.setattr(shipsim.motion.bem.solve, "DEFAULT_OMEGA", ...)``), not on this package.
"""

from ...ship.hydrostatics import DEFAULT_RADII, Hydrostatics, hydrostatics, parametric_hull
from ...ship.meshops import (PANELS_PER_WAVELENGTH, REFINE_TRIGGER, clip_mesh, is_port_starboard_symmetric,
                             mesh_sha256, panel_size_rule, refine_mesh, wetted_hull)
from .solve import (CAPYTAINE_REQUIREMENT, DEFAULT_HEADINGS_DEG, DEFAULT_OMEGA, DRIFT_DAMPING, DRIFT_PERIOD,
                    BEMResult, capytaine_body, compute_raos, natural_frequency, raos_from_bem, solve_bem,
                    viscous_roll_damping)
from .table import (BEM_MODEL_VERSION, BOX_TABLE, DEFAULT_SPEEDS, DEFAULT_TABLE, KEEPING_CLIP, bem_table, box_table,
                    build_default_table, MAX_BEM_PANELS, cache_writable, check_bem_work, estimate_panels, expected_solve_s,
                    verified_table,
                    cache_dir, cached_bem_table, default_table, main_rao, read_provenance, source_checkout,
                    table_destination, table_roll_period, write_bem_table, write_rao_table)

__all__ = [
    "BEMResult", "BEM_MODEL_VERSION", "CAPYTAINE_REQUIREMENT", "DEFAULT_HEADINGS_DEG", "DEFAULT_OMEGA", "DEFAULT_RADII",
    "BOX_TABLE", "DEFAULT_SPEEDS", "DEFAULT_TABLE", "box_table", "DRIFT_DAMPING", "DRIFT_PERIOD", "Hydrostatics", "KEEPING_CLIP",
    "PANELS_PER_WAVELENGTH", "REFINE_TRIGGER", "bem_table", "build_default_table", "cache_dir", "cached_bem_table",
    "capytaine_body", "clip_mesh", "compute_raos", "default_table", "hydrostatics", "is_port_starboard_symmetric",
    "main_rao", "mesh_sha256", "natural_frequency", "panel_size_rule", "parametric_hull", "raos_from_bem",
    "read_provenance", "refine_mesh", "solve_bem", "source_checkout", "table_destination", "table_roll_period",
    "viscous_roll_damping", "wetted_hull", "write_bem_table", "write_rao_table", "MAX_BEM_PANELS", "cache_writable",
    "check_bem_work", "estimate_panels", "expected_solve_s", "verified_table",
]
