"""Build stage: a validated :class:`shipsim.config.Scenario` -> the run's objects (the only code that reads it).

:func:`plan` builds everything cheap (radar, sea spectrum, ship, scatterers, track, receive window, the sea surface
for the backends) and estimates the work and memory of every large product, refusing past :data:`LIMITS` with the
numbers. ``shipsim validate`` runs exactly this, so it refuses what ``shipsim run`` would, before the first pulse.
:func:`build` adds what costs time: the motion model (the frozen random sea) and the backend.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import warnings

import numpy as np

from ..backends.base import BackendContext, SeaSurface
from ..constants import C0, KNOT
from ..errors import ConfigError
from .plan import (BLOCK_PULSES, STREAMS, BackendSpec, CaseSpec, Estimates, IsarSpec, MotionSpec, Plan, Products,
                   RangeWindow, ReferenceTrack, StftGeometry, Switches, stft_parameters, streams)

#: limits of one run (docs/errors.md): bytes held in memory, motion component-samples, spectrogram cells
LIMITS = {
    "memory_bytes": 6 * 2**30,
    "motion_components": 400_000,
    "motion_component_samples": 2.0e11,
    "rao_evaluations": 2.0e8,
    "spectrogram_cells": 2.0e8,
}
__all__ = ["plan", "build_motion", "build_backend", "BLOCK_PULSES", "STREAMS", "streams", "LIMITS", "Plan",
           "RangeWindow"]


def _as_config_error(key, fn, *a, **k):
    """Call a physics builder; a ValueError naming its own parameter becomes a ConfigError naming ``key``."""
    try:
        return fn(*a, **k)
    except ConfigError:
        raise
    except ValueError as e:
        raise ConfigError(f"{key}: {e}") from None


def build_spectrum(sea):
    """WaveSpectrum from the ``sea`` section (:class:`shipsim.config.Sea`)."""
    from ..sea.seastate import sea_state
    from ..sea.spectra import make_spectrum

    if sea.hs_m is not None:
        hs, tp_table = float(sea.hs_m), None
    else:
        st = sea_state(sea.sea_state)
        hs, tp_table = st.hs, st.tp
    if sea.spectrum == "ittc":
        return _as_config_error("sea", make_spectrum, "ittc", hs)
    tp = sea.tp_s if sea.tp_s is not None else tp_table
    if tp is None:
        raise ConfigError(f"sea.tp_s: sea state {sea.sea_state} has no tabulated period; give sea.tp_s")
    return _as_config_error("sea", make_spectrum, sea.spectrum, hs, tp=tp, gamma=sea.gamma)


_HULLS = {}


#: most faces of a user's hull mesh (docs/errors.md): the hull model's hydrostatics and waterline took 85 s for a
#: 500 000-face triangle soup here; ship-size hulls need far fewer (the LCU 1610's mesh has 112, a BEM solve at most 5000 panels)
MAX_HULL_FACES = 200_000


def scenario_hull(cfg):
    """The scenario's :class:`shipsim.ship.model.HullModel` (:func:`build_hull` of its ``ship`` section and its
    scene), for ``shipsim ship``: the command reads the plan's builders, never the scenario."""
    return build_hull(cfg.ship, cfg.scene)


def build_hull(ship, scene=None):
    """The run's :class:`shipsim.ship.model.HullModel` from the ``ship`` section (``ship.hull``, ``ship.loading``,
    ``ship.parametric``, and the particulars a hull is rebuilt with: docs/ship-model.md); ``scene``: the run's
    scene XML, whose hull mesh is the ship when ``ship.hull`` is left at its default and that mesh is not the
    packaged LCU 1610 hull. Built once per process for each distinct input."""
    import filecmp
    import json

    from ..ship import model as hm

    kind = ship.hull_kind
    path = ship.hull_file
    if kind == "lcu1610" and scene is not None:
        from ..resources import mesh_path
        from ..rt.scenefile import scene_files

        sh = scene_files(scene, None)[1]
        if not filecmp.cmp(sh, mesh_path("lcu1610.ply"), shallow=False):
            kind, path = "mesh", sh
    key = json.dumps([kind, path, ship.loading, ship.length_m, ship.beam_m, ship.draught_m, ship.gm_m,
                      ship.roll_damping, ship.parametric.model_dump() if ship.parametric is not None else None,
                      os.path.getmtime(path) if path and os.path.isfile(path) else None], default=str)
    if key in _HULLS:
        return _HULLS[key]
    if kind == "mesh":
        from ..ship.mesh import mesh_counts

        nf = _as_config_error("ship.hull", mesh_counts, path)[1]  # from the header, before the mesh is read
        if nf > MAX_HULL_FACES:
            raise ConfigError(f"ship.hull: {path}: {nf} faces, above the limit {MAX_HULL_FACES} of a hull mesh (its "
                              "hydrostatics take ~0.2 ms a face); decimate the mesh")
        model = _as_config_error("ship.hull", hm.from_mesh, path, gm=ship.gm_m)
    elif kind == "lcu1610":
        model = hm.lcu1610(ship.loading)
    elif kind == "box":
        model = _as_config_error("ship", hm.box_hull, ship.length_m, ship.beam_m, ship.draught_m, gm=ship.gm_m)
    elif kind == "wigley":
        kw = {k: v for k, v in (("length", ship.length_m), ("beam", ship.beam_m), ("draught", ship.draught_m))
              if v is not None}
        model = _as_config_error("ship", hm.wigley, **kw)
    elif kind == "s175":
        model = _as_config_error("ship.hull", hm.s175)
    else:
        model = _as_config_error("ship.parametric", hm.parametric, ship.parametric.model_dump())
    if ship.gm_m is not None and kind not in ("box", "mesh"):
        model = model.with_gm(ship.gm_m)
    if ship.roll_damping is not None:
        import dataclasses as dc

        model = dc.replace(model, roll_damping=float(ship.roll_damping),
                           closed_form=None if model.closed_form is None else dc.replace(
                               model.closed_form, roll_damping=float(ship.roll_damping)))
    _HULLS[key] = model
    return model


def build_ship(ship, scene=None, hull=None):
    """(ShipParticulars, RAO callable) from the ``ship`` section: the particulars of the run's hull
    (:func:`build_hull`; its hydrostatics, or the box's stated set) and its RAOs (``ship.rao``)."""
    from ..motion.rao import ClosedFormRAO, load_rao_table

    model = build_hull(ship, scene) if hull is None else hull
    part = model.particulars()
    if ship.roll_period_s is not None:
        part = _as_config_error("ship", dataclasses.replace, part, roll_period=float(ship.roll_period_s))
    if ship.rao == "table":
        return part, load_rao_table(ship.rao_table)
    if ship.rao == "closed_form":
        return part, ClosedFormRAO(part)
    return part, bem_raos(ship, part, model)


class PendingBEM:
    """RAOs by a BEM solve that the cache does not hold yet: solved on the first call (in
    :func:`build_motion`, before the first pulse), so ``shipsim validate`` stays quick. Callable like a
    :class:`~shipsim.motion.rao.TableRAO`; ``mesh``: the hull mesh path (or None), ``arrays`` its (vertices,
    faces), ``loading``: the hull's mass, kg and radii (:meth:`~shipsim.ship.model.HullModel.bem_inputs`).

    ``on_solve``: None, or ``on_solve(panels)`` called just before the solve with its estimated panel count
    (:func:`shipsim.motion.bem.check_bem_work`), returning None or a progress callable ``progress(done, total)``
    per solved frequency (with an optional ``close()``): how the CLI says the expected time and shows an ETA.
    :meth:`panels` gives the estimate without solving (``shipsim validate``)."""

    def __init__(self, mesh, particulars, on_solve=None, arrays=None, loading=None):
        import threading

        self.mesh, self.particulars, self.on_solve = mesh, particulars, on_solve
        self._arrays = arrays
        self.loading = dict(loading or {})
        self._table = None
        self._lock = threading.Lock()

    def panels(self):
        """About how many panels the solve takes (after refinement) [-]."""
        from ..motion import bem

        return bem.check_bem_work(*self._mesh_arrays())

    def table(self):
        with self._lock:
            if self._table is None:
                from ..motion import bem

                bar = self.on_solve(self.panels()) if self.on_solve is not None else None
                try:
                    self._table = bem.bem_table(self._mesh_arrays(), self.particulars, speeds=bem.DEFAULT_SPEEDS,
                                                progress=bar, **self.loading)
                finally:
                    if bar is not None and hasattr(bar, "close"):
                        bar.close()
            return self._table

    def _mesh_arrays(self):
        if self._arrays is not None:
            return self._arrays
        from ..ship.mesh import read_mesh

        return read_mesh(self.mesh)

    def __call__(self, omega, chi, speed=0.0):
        return self.table()(omega, chi, speed)


def bem_raos(ship, part, model):
    """The ``ship.rao: bem`` RAOs of the hull ``model``: the packaged table of the LCU 1610 at full load (or of the
    box test hull) when the hull and its loading are those (no solve, no Capytaine), else the cached table of this
    hull and loading, else a :class:`PendingBEM` (which needs Capytaine: checked here, before the first pulse)."""
    import importlib.util

    from ..motion import bem

    plain = ship.gm_m is None and ship.roll_damping is None
    if plain and model.name == "lcu1610" and model.info.get("loading") == "full":
        return bem.default_table()
    if plain and model.name == "box" and all(x is None for x in (ship.length_m, ship.beam_m, ship.draught_m)):
        return bem.box_table()
    mesh = model.mesh()
    loading = model.bem_inputs()
    cached = bem.cached_bem_table(mesh, part, speeds=bem.DEFAULT_SPEEDS, **loading)
    if cached is not None:
        return cached
    try:  # the solve's size, before anything solves (a 40 km hull, a 5-million-face mesh)
        bem.check_bem_work(*mesh, where="ship.hull_mesh" if ship.hull_file else "ship.hull")
    except ValueError as e:
        raise ConfigError(str(e)) from None
    if importlib.util.find_spec("capytaine") is None:
        what = f"the hull {ship.hull_file}" if ship.hull_file else f"the {model.name} hull and this loading"
        raise ConfigError(f"ship.rao: 'bem' for {what} needs a BEM solve, and Capytaine is not installed: "
                          "pip install 'shipsim[bem]', or set ship.rao: closed_form")
    return PendingBEM(model.info.get("path"), part, arrays=mesh, loading=loading)


def build_scatterers(ship, rng=None, hull=None, wavelength=0.1, grazing_rad=0.0):
    """The scatterer set of the ``ship`` section: the hull's own points (``ship.scatterers: hull``, derived from
    its mesh at the radar's ``wavelength`` [m] and grazing angle, :func:`shipsim.ship.points.hull_points`; the
    box test hull keeps its 100 hand-placed points), or a file (mesh sampling seeded from ``rng``, the run's mesh
    stream)."""
    from ..ship.scatterers import load_scatterers

    if ship.scatterers in ("hull", "lcu1610"):
        from ..ship.points import hull_points

        model = build_hull(ship) if hull is None else hull
        if model.legacy_points is not None:
            return model.legacy_points
        try:
            return hull_points(model, wavelength, grazing_rad=grazing_rad)
        except ValueError as e:  # the work limit of the points' visibility test: refused before the first pulse
            raise ConfigError(f"ship.hull {ship.hull}: {e}") from None
    seed = int(rng.integers(2**31)) if rng is not None else 0
    return load_scatterers(ship.scatterers, num_points=ship.num_points, seed=seed)


def build_radar(r):
    """:class:`shipsim.radar.radar.Radar` from the ``radar`` section (its pulse is checked here too)."""
    from ..radar.radar import Radar, db_to_lin

    def named(fn):  # a ValueError naming a Radar/LFMPulse parameter becomes one naming the key the user wrote
        try:
            return fn()
        except ConfigError:
            raise
        except ValueError as e:
            name, sep, rest = str(e).partition(":")
            key = _RADAR_KEYS.get(name.strip()) if sep else None
            raise ConfigError(f"{key}:{rest}" if key else f"radar: {e}") from None

    radar = named(lambda: Radar(position=(0.0, 0.0, float(r.height_m)), carrier=float(r.carrier_hz),
                                bandwidth=float(r.bandwidth_hz), prf=float(r.prf_hz),
                                pulse_width=float(r.pulse_width_s), fs=float(r.sampling_rate_hz),
                                peak_power=float(r.peak_power_w), gain=db_to_lin(r.antenna_gain_db),
                                losses=db_to_lin(r.losses_db), noise_figure=db_to_lin(r.noise_figure_db),
                                temperature=float(r.temperature_k), window=r.window,
                                edge_fraction=float(r.pulse_edge_fraction), floor_db=float(r.sidelobe_floor_db)))
    named(lambda: radar.pulse.response_table)
    return radar


#: the radar section's keys by the parameter names of Radar and LFMPulse (errors name the key the user wrote)
_RADAR_KEYS = {"width": "radar.pulse_width_s", "pulse_width": "radar.pulse_width_s", "bandwidth": "radar.bandwidth_hz",
               "fs": "radar.sampling_rate_hz", "carrier": "radar.carrier_hz", "prf": "radar.prf_hz",
               "window": "radar.window", "edge_fraction": "radar.pulse_edge_fraction",
               "floor_db": "radar.sidelobe_floor_db", "peak_power": "radar.peak_power_w",
               "temperature": "radar.temperature_k", "position": "radar.height_m"}


def build_sea_surface(sea, carrier, polarization="V", hs=0.0):
    """:class:`SeaSurface` of the ``sea`` section at the carrier [Hz] (``polarization`` of the radar; ``hs`` the
    run's significant wave height [m], for ``sea.roughness``)."""
    from ..sea.water import sea_permittivity

    eps = _as_config_error("sea", sea_permittivity, carrier, sea.permittivity, sea.conductivity_s_m,
                           sea.temperature_c, sea.salinity_psu)
    return SeaSurface(reflect=bool(sea.reflect), permittivity=eps, explicit=sea.permittivity is not None,
                      permittivity_real=sea.permittivity, conductivity_s_m=sea.conductivity_s_m,
                      temperature_c=sea.temperature_c, salinity_psu=sea.salinity_psu, polarization=polarization,
                      roughness=sea.roughness, sigma_h=float(hs) / 4, wavelength=C0 / carrier)


def speed_and_encounter_angle(cfg):
    """(ship speed through the water [m/s], encounter angle chi of the waves [rad]) of a scenario: ``ship.speed_kn``
    and ``sea.heading_deg`` at the config's edge, converted here once (docs/conventions.md)."""
    return cfg.ship.speed_kn * KNOT, math.radians(cfg.sea.heading_deg)


def build_clutter(cfg, radar, window, track, scat, spectrum, chi):
    """The clutter cells of the run (:func:`shipsim.clutter.source.build_cells`), or None for ``sea.clutter:
    off``; ``chi`` the waves' encounter angle [rad] (:func:`speed_and_encounter_angle`; the course is the
    track's); returns (cells, notices): the models' validity warnings as one-line notices."""
    sea = cfg.sea
    if sea.clutter == "off":
        return None, []
    from ..clutter.reflectivity import sea_state_of
    from ..clutter.source import ClutterInputs, build_cells

    hs = float(spectrum.hs)
    ss = float(sea.sea_state) if sea.sea_state is not None else sea_state_of(hs)
    inputs = ClutterInputs(model=sea.clutter, polarization=cfg.radar.polarization,
                           azimuth_beamwidth=math.radians(cfg.radar.azimuth_beamwidth_deg),
                           elevation_beamwidth=math.radians(cfg.radar.elevation_beamwidth_deg),
                           earth=cfg.geometry.earth, course=float(track.course),
                           chi=float(chi), shape=sea.clutter_shape,
                           texture_time_s=float(sea.clutter_texture_time_s),
                           texture_length_m=float(sea.clutter_texture_length_m),
                           velocity_spread_m_s=float(sea.clutter_velocity_spread_m_s),
                           raw_iq=bool(cfg.outputs.raw_iq))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        cells = _as_config_error("sea.clutter", build_cells, inputs, radar, window, track, scat, hs, ss)
    return cells, [str(w.message) for w in caught]


#: effective earth radius [m] for the radar horizon: 4/3 of the mean 6371 km (standard refraction)
EARTH_RADIUS_EFFECTIVE_M = 4.0 / 3.0 * 6371.0e3


def horizon_notice(radar, track, scat, t):
    """[notice] when the ship's highest point lies beyond the radar horizon over the whole track, else []: the
    4/3-earth horizon sqrt(2 R_e h_radar) + sqrt(2 R_e h_top) [m] (``h_top`` the highest scatterer above the sea
    [m]). The simulation has a flat earth, so its echoes there are not what such a radar would see."""
    h_r = max(float(radar.position[2]), 0.0)
    h_t = max(float(np.max(scat.positions[:, 2])), 0.0)
    horizon = math.sqrt(2 * EARTH_RADIUS_EFFECTIVE_M * h_r) + math.sqrt(2 * EARTH_RADIUS_EFFECTIVE_M * h_t)
    r = np.linalg.norm(track.mean_position(t) - np.asarray(radar.position)[None, :], axis=1)
    if float(r.min()) <= horizon:
        return []
    return [f"geometry.range_m: the ship ({float(r.min()) / 1e3:.1f} km) is beyond the radar horizon "
            f"{horizon / 1e3:.1f} km (4/3 earth; radar {h_r:g} m up, ship's top {h_t:.1f} m): a real radar would "
            "not see it (this flat-earth run still computes its free-space echoes)"]


def receive_window(cfg, track, radar, scat, t, block=None):
    """The receive window (``radar.range_gate``): one window covering every scatterer over the whole track plus
    margins (or a fixed ``radar.range_window_m`` about the track's middle), or a gate on the ship's mean track
    moved in whole bins from one block of ``block`` pulses to the next. Refuses a ship inside the blind range
    (pulse_width_s * c / 2)."""
    block = block or BLOCK_PULSES
    rp = np.asarray(radar.position)
    r = np.linalg.norm(track.mean_position(t) - rp[None, :], axis=1)
    reach = float(np.max(np.linalg.norm(scat.positions, axis=1)))
    margin = 10.0 + 4.0 * radar.range_resolution
    blind = radar.pulse_width * C0 / 2
    if r.min() - reach <= blind:
        raise ConfigError(f"geometry.range_m: the ship (reaching {reach:.0f} m from its reference point) comes "
                          f"within the radar's blind range {blind:.0f} m (radar.pulse_width_s * c / 2), got "
                          f"{cfg.geometry.range_m:g}")
    sp = radar.bin_spacing
    if cfg.radar.range_window_m is not None:
        mid = 0.5 * (r.min() + r.max())
        lo, hi = mid - cfg.radar.range_window_m / 2, mid + cfg.radar.range_window_m / 2
    else:
        lo, hi = r.min() - reach - margin, r.max() + reach + margin
    lo = max(lo, blind)
    fixed = RangeWindow(tau0=2 * lo / C0, num_bins=int(math.ceil((hi - lo) / sp)) + 1, spacing=sp)
    mode = cfg.radar.range_gate
    if cfg.radar.range_window_m is not None or mode == "fixed":
        return fixed
    nblk = -(-t.size // block)
    pad = np.full(nblk * block, r[-1])
    pad[: r.size] = r
    rb = pad.reshape(nblk, block)
    # a gate also holds the compressed response's tails down to the synthesis floor (M bins each side), so moving
    # it never truncates them
    tail = margin + radar.pulse.response_table[1] * sp
    lo_b = np.maximum(rb.min(axis=1) - reach - tail, blind)
    hi_b = rb.max(axis=1) + reach + tail
    shift = np.floor((lo_b - lo_b[0]) / sp).astype(np.int64)
    start = lo_b[0] + shift * sp
    num_bins = int(math.ceil(float(np.max(hi_b - start)) / sp)) + 1
    if mode == "auto" and 2 * num_bins >= fixed.num_bins:
        return fixed
    return RangeWindow(tau0=2 * lo_b[0] / C0, num_bins=num_bins, spacing=sp, shift=shift)


def estimate(cfg, npulses, num_bins, nscat, ncases, num_samples_pulse, ndirections, to_file=False, stft=None):
    """Work and memory of a run [bytes, counts] (docs/errors.md). ``to_file``: the echoes, raw IQ and
    per-scatterer Doppler go to a result file block by block (``shipsim run``), so only a block of them is held
    (all echoes still, for the incoherent spectrogram). ``stft``: the spectrogram's (length, hop, nfft) [pulses]
    (default: :func:`stft_lengths` of the scenario, an auto window taken as 128 pulses)."""
    pr = cfg.processing
    length, hop, nfft = stft if stft is not None else stft_lengths(pr, npulses, 1.0)
    frames = max(1, (npulses - length) // hop + 1)
    ncomp = cfg.motion.num_frequencies * ndirections
    held = min(npulses, BLOCK_PULSES) if to_file else npulses  # pulses of echoes held per case
    per = 1 if to_file else ncases
    est = {
        "echo_bytes": (npulses * ncases if pr.range_bins == "incoherent" else held * per) * num_bins * 16,
        "noise_bytes": min(npulses, BLOCK_PULSES) * num_bins * 16 * 2 if cfg.radar.noise else 0,
        "doppler_bytes": held * per * nscat * 8,
        "slow_time_bytes": npulses * 16 * ncases,
        "motion_bytes": npulses * 6 * 8 * 3 * ncases,
        "raw_bytes": held * per * (num_bins + num_samples_pulse) * 16 if cfg.outputs.raw_iq else 0,
        "spectrogram_cells": frames * nfft * ncases * (num_bins if pr.range_bins == "incoherent" else 1),
        "range_doppler_bytes": (min(pr.cpi_pulses, npulses) * num_bins * 24 * ncases if cfg.outputs.range_doppler
                                else 0),
        "motion_components": ncomp,
        "motion_component_samples": float(ncomp) * npulses * ncases * 3,
        # per direction bin: the quadrature nodes on the 20001-point grid (5 when spread) plus the components
        "rao_evaluations": float(ndirections) * 20001 * (5 if ndirections > 1 or cfg.sea.spreading != "none" else 1)
                           + float(ncomp),
    }
    raw_file = npulses * (num_bins + num_samples_pulse) * 8 * ncases if cfg.outputs.raw_iq else 0
    est["file_bytes"] = (npulses * (num_bins * 8 + nscat * 4) * ncases + raw_file
                         + est["spectrogram_cells"] * 4 + npulses * 6 * 8 * 2 * ncases)  # float32, uncompressed
    est["memory_bytes"] = (est["echo_bytes"] + est["noise_bytes"] + est["doppler_bytes"] + est["motion_bytes"]
                           + est["slow_time_bytes"]
                           + est["raw_bytes"] + est["spectrogram_cells"] * 24 + est["range_doppler_bytes"])
    return est


def check_limits(est, npulses, num_bins, nscat, ncases):
    """Refuse a run past :data:`LIMITS`, naming the key to change and the numbers."""
    gib = 2**30
    if est["spectrogram_cells"] > LIMITS["spectrogram_cells"]:
        raise ConfigError(f"processing.spectrogram_hop: the spectrograms have {est['spectrogram_cells']:.3g} cells "
                          f"(frames x spectrogram_nfft x cases), above the limit {LIMITS['spectrogram_cells']:.3g}; "
                          "raise spectrogram_hop or lower spectrogram_nfft")
    if est["memory_bytes"] > LIMITS["memory_bytes"]:
        raise ConfigError(f"duration_s: the run needs about {est['memory_bytes'] / gib:.1f} GiB "
                          f"({npulses} pulses x {num_bins} range bins x {nscat} scatterers x {ncases} cases, raw IQ, "
                          f"spectrograms), above the limit {LIMITS['memory_bytes'] / gib:.0f} GiB; shorten the run, "
                          "the range window or the products")
    if est["motion_components"] > LIMITS["motion_components"]:
        raise ConfigError(f"motion.num_frequencies: {est['motion_components']} wave components (num_frequencies x "
                          f"sea.num_directions), above the limit {LIMITS['motion_components']}")
    if est["motion_component_samples"] > LIMITS["motion_component_samples"]:
        raise ConfigError(f"motion.num_frequencies: {est['motion_component_samples']:.3g} component-samples of "
                          f"motion synthesis ({est['motion_components']} components x {npulses} pulses x {ncases} "
                          f"cases x 3), above the limit {LIMITS['motion_component_samples']:.3g} (about "
                          f"{LIMITS['motion_component_samples'] / 1.5e9 / 60:.0f} min)")
    if est["rao_evaluations"] > LIMITS["rao_evaluations"]:
        raise ConfigError(f"sea.num_directions: {est['rao_evaluations']:.3g} RAO evaluations, above the limit "
                          f"{LIMITS['rao_evaluations']:.3g}")



def reference_track(radar, track, t):
    """:class:`ReferenceTrack` of the mean-track reference point: two-way length [m] [P] and bulk Doppler [Hz]
    [P] at the pulse times ``t`` [s] [P]."""
    rp = np.asarray(radar.position)
    mp = track.mean_position(t)
    ref_len = 2 * np.linalg.norm(mp - rp[None, :], axis=1)
    u_ref = (mp - rp[None, :]) / (ref_len[:, None] / 2)
    vel = np.asarray(track.velocity, float)  # u_ref . v written out: a BLAS gemv may split by thread count
    f_bulk = -(2 / radar.wavelength) * (u_ref[:, 0] * vel[0] + u_ref[:, 1] * vel[1] + u_ref[:, 2] * vel[2])
    return ReferenceTrack(two_way_length=ref_len, bulk_doppler=f_bulk)


def stft_lengths(proc, npulses, prf, rule=None, pad=2):
    """(length, hop, nfft) [pulses] of the spectrogram of the ``processing`` section for a record of ``npulses``:
    ``spectrogram_length: auto`` takes the window of ``rule`` (:func:`stft_window_rule`), ``spectrogram_nfft:
    auto`` the next power of two >= twice the window (:func:`shipsim.radar.window.auto_nfft`). A hop longer than
    the chosen window or an FFT shorter than it is refused (one line naming the key)."""
    from ..radar.window import auto_nfft

    length = proc.spectrogram_length
    auto = length == "auto"
    if auto:
        length = int(rule["pulses"]) if rule is not None else 128
    length = min(int(length), int(npulses))
    nfft = proc.spectrogram_nfft
    nfft = auto_nfft(length, pad) if nfft == "auto" else nfft
    # a record shorter than the hop is one window of the whole record (the hop clipped to it), as before auto: a
    # 0.01 s record with every spectrogram key at its default is not refused
    if auto and proc.spectrogram_hop > length and length < int(npulses):
        raise ConfigError(f"processing.spectrogram_hop: must be <= spectrogram_length (auto: {length} pulses), got "
                          f"{proc.spectrogram_hop}")
    if auto and nfft is not None and nfft < length:
        raise ConfigError(f"processing.spectrogram_nfft: must be >= spectrogram_length (auto: {length} pulses), "
                          f"got {nfft}")
    return stft_parameters(length, proc.spectrogram_hop, nfft, npulses)


def stft_window_rule(cases, spectrum, rao, part, speed, chi, scat, radar, track, t):
    """The ``spectrogram_length: auto`` window (docs/models.md, "Spectrogram window"): for every case, the rms
    micro-Doppler and chirp rate of its DOFs (:func:`shipsim.radar.window.micro_doppler_rms`, line of sight at
    the record's middle) and its window T_c = min(T_res, T_chirp) [s] (a case whose spread is below 1 / record
    has none); the run's window combines them, :func:`shipsim.radar.window.combine` (sqrt(shortest x longest),
    bounded and rounded). Returns a JSON-able dict: pulses, seconds, and per case its
    spread_hz, chirp_hz_s, t_s; ``t_lo_s``, ``t_hi_s`` the shortest and longest T_c (a sweep combines them).
    RAOs whose BEM solve is still pending (:class:`PendingBEM`) are replaced by the closed-form RAOs of the same
    particulars here (the rule must not start a solve)."""
    from ..motion.rao import ClosedFormRAO
    from ..radar import window as rw

    if isinstance(rao, PendingBEM):
        rao = ClosedFormRAO(part)
    tm = np.asarray([t[t.size // 2]]) if t.size else np.zeros(1)
    rp = np.asarray(radar.position, float)
    los = track.mean_position(tm)[0] - rp
    los = los / np.linalg.norm(los)
    c, s = math.cos(track.course), math.sin(track.course)
    los_b = np.array([c * los[0] + s * los[1], -s * los[0] + c * los[1], los[2]])  # Rz(-course) u
    per, ts = {}, []
    for case in cases:
        sf, sk = rw.micro_doppler_rms(spectrum, rao, speed, chi, case.dofs, scat.positions, los_b,
                                      radar.wavelength, n=2001)
        f, k = (float(np.max(sf)), float(np.max(sk))) if sf.size else (0.0, 0.0)
        info = rw.window_rule(f, k, radar.prf, t.size)[1]
        # a case whose spread the whole record cannot resolve (roll in head seas) has no say in the window
        keep = math.isfinite(info["t_s"]) and info["spread_hz"] * t.size / radar.prf >= 1.0
        per[case.name] = {"rms_hz": f, "spread_hz": info["spread_hz"], "chirp_hz_s": k,
                          "t_s": info["t_s"] if keep else math.nan}
        if keep:
            ts.append(info["t_s"])
    return combine_window_rule(per, ts, radar.prf, t.size)


def combine_window_rule(per, ts, prf, npulses):
    """The window of several rule windows ``ts`` [s] (cases of a run, or members of a sweep):
    :func:`shipsim.radar.window.combine`; ``per`` the per-case details kept in the returned dict (see
    :func:`stft_window_rule`)."""
    from ..radar import window as rw

    fin = [t for t in ts if math.isfinite(t)]
    n, t, limited = rw.combine(fin, prf, npulses)
    return {"pulses": int(n), "seconds": n / prf, "t_s": t, "t_lo_s": min(fin) if fin else math.nan,
            "t_hi_s": max(fin) if fin else math.nan, "limited": limited, "cells": rw.CELLS, "cases": per}


def stft_summary(stft, prf):
    """One line for the user: the spectrogram's window, FFT and hop [pulses and s], and for an auto window the
    rule's inputs (each case's expected spread and chirp rate, docs/models.md "Spectrogram window")."""
    line = (f"spectrogram window {stft.length} pulses ({stft.length / prf:.3g} s, {prf / stft.length:.3g} Hz "
            f"resolution), FFT {stft.nfft}, hop {stft.hop}")
    if not stft.auto or not stft.rule:
        return line + " (as given)"
    r = stft.rule
    cases = ", ".join(f"{n} {c['spread_hz']:.3g} Hz / {c['chirp_hz_s']:.3g} Hz/s" for n, c in r["cases"].items())
    why = f"; {r['limited']}" if r["limited"] else ""
    return line + f" (auto from the expected micro-Doppler spread / rms chirp rate: {cases}{why})"


def stft_geometry(proc, npulses, prf, rule=None, pad=2):
    """:class:`StftGeometry` of the ``processing`` section for a record of ``npulses`` at ``prf`` [Hz] (``rule``:
    the ``spectrogram_length: auto`` window, :func:`stft_window_rule`; ``pad``: zero padding of an auto FFT)."""
    from ..radar.processing import spectrogram_axes

    length, hop, nfft = stft_lengths(proc, npulses, prf, rule, pad)
    doppler, frames = spectrogram_axes(npulses, prf, proc.spectrogram_window, length, hop, nfft)
    return StftGeometry(window=proc.spectrogram_window, length=length, hop=hop, nfft=nfft, doppler=doppler,
                        frames=frames, auto=proc.spectrogram_length == "auto",
                        rule=rule if proc.spectrogram_length == "auto" else None)


def backend_spec(cfg, ctx_kw):
    """:class:`BackendSpec` of the scenario's ``backend``: its class from the registry, its options validated
    by the class's ``options_model`` (the scenario section of its name for a built-in, ``backend_options`` for a
    plug-in) and its plan-time :meth:`~shipsim.backends.base.Backend.check` run (warnings -> notices). Returns
    (spec, notices)."""
    from pydantic import ValidationError

    from ..backends import registry

    cls = _as_config_error("backend", registry.get, cfg.backend)
    user = dict(cfg.backend_options or {})
    section = cfg.backend if cfg.backend in type(cfg).model_fields else None
    if section is not None:  # a built-in's options: its own, already validated, scenario section
        if user:
            raise ConfigError(f"backend_options: the {cfg.backend} backend takes its options from the "
                              f"'{cfg.backend}:' section, got {sorted(user)}")
        options = getattr(cfg, section)
    elif cls.options_model is None:
        if user:
            raise ConfigError(f"backend_options: the {cfg.backend} backend takes no options, got {sorted(user)}")
        options = None
    else:
        from ..config import format_error

        try:
            options = cls.options_model.model_validate(user)
        except ValidationError as e:
            raise ConfigError(f"backend_options.{format_error(e)}") from None
    ctx = BackendContext(options=options, **ctx_kw)
    with warnings.catch_warnings(record=True) as caught:  # a backend's warnings are the run's notices
        warnings.simplefilter("always")
        cls.check(ctx)
    return BackendSpec(name=cfg.backend, cls=cls, context=ctx), [str(w.message) for w in caught]


def plan(cfg, to_file=False):
    """Build the cheap objects of a run and check its limits (see the module docstring); ``to_file``: the run
    writes its echoes to a result file as it goes (``shipsim run``; see :func:`estimate`). Returns the typed
    :class:`~shipsim.pipeline.plan.Plan`."""
    from ..sea.spreading import direction_bins
    from ..ship.kinematics import ShipTrack

    rngs = streams(cfg.seed)  # the plan uses only the mesh stream; the run makes its own set
    radar = build_radar(cfg.radar)
    spectrum = build_spectrum(cfg.sea)
    hull_file = cfg.ship.hull_file
    if hull_file is not None and not os.path.isfile(hull_file):
        key = "ship.hull_mesh" if cfg.ship.hull_mesh is not None else "ship.hull"
        raise ConfigError(f"{key}: {hull_file}: file not found")
    if cfg.scene is not None and not os.path.isfile(cfg.scene):
        raise ConfigError(f"scene: {cfg.scene}: scene file not found")
    hull = build_hull(cfg.ship, cfg.scene)
    part, rao = build_ship(cfg.ship, cfg.scene, hull)
    notices = []
    speed, chi = speed_and_encounter_angle(cfg)
    table_speeds = getattr(rao, "speed", None)
    if table_speeds is not None and speed > float(np.max(table_speeds)) * (1 + 1e-9):
        notices.append(f"ship.speed_kn: {cfg.ship.speed_kn:g} kn is above the fastest speed of the RAO table "
                       f"({float(np.max(table_speeds)) / KNOT:.3g} kn); its RAOs are held at that speed")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        scat = build_scatterers(cfg.ship, rngs["mesh"], hull, radar.wavelength,
                                math.atan2(float(cfg.radar.height_m), float(cfg.geometry.range_m)))
    notices += [str(w.message) for w in caught]  # e.g. the loaders' SubmergedScatterersWarning
    track = ShipTrack((float(cfg.geometry.range_m), 0.0, 0.0), math.radians(cfg.course_deg), speed)
    npulses = cfg.num_pulses
    t = np.arange(npulses) / radar.prf
    window = receive_window(cfg, track, radar, scat, t)
    notices += horizon_notice(radar, track, scat, t)
    pr = cfg.processing
    rb = pr.range_bins
    if isinstance(rb, int) and not (0 <= rb < window.num_bins):
        raise ConfigError(f"processing.range_bins: bin {rb} outside the window of {window.num_bins} bins")
    cases = tuple(CaseSpec(name=n, dofs=tuple(d)) for n, d in cfg.run_cases)
    ndir = direction_bins(chi, cfg.sea.spreading, cfg.sea.spreading_s, cfg.sea.num_directions)[0].size
    rule = (stft_window_rule(cases, spectrum, rao, part, speed, chi, scat, radar, track, t)
            if pr.spectrogram_length == "auto" else None)
    stft = stft_geometry(pr, npulses, radar.prf, rule)
    est = estimate(cfg, npulses, window.num_bins, len(scat), len(cases), radar.pulse.num_samples, ndir, to_file,
                   stft=(stft.length, stft.hop, stft.nfft))
    if pr.spectrogram_nfft == "auto" and stft.nfft > stft.length and \
            est["spectrogram_cells"] > LIMITS["spectrogram_cells"]:  # a long record: an auto FFT is not padded
        stft = stft_geometry(pr, npulses, radar.prf, rule, pad=1)
        est = estimate(cfg, npulses, window.num_bins, len(scat), len(cases), radar.pulse.num_samples, ndir,
                       to_file, stft=(stft.length, stft.hop, stft.nfft))
    isar = isar_spec(cfg, npulses, radar, scat)
    if isar is not None and to_file and pr.range_bins != "incoherent":  # the ISAR product keeps every echo
        est["isar_echo_bytes"] = npulses * len(cases) * window.num_bins * 16
        est["memory_bytes"] += est["isar_echo_bytes"]
    check_limits(est, npulses, window.num_bins, len(scat), len(cases))
    sea = build_sea_surface(cfg.sea, radar.carrier, cfg.radar.polarization, getattr(spectrum, "hs", 0.0))
    clutter, clutter_notes = build_clutter(cfg, radar, window, track, scat, spectrum, chi)
    notices += clutter_notes
    from ..ship.model import mesh_file

    hull_path = hull.info.get("path") or mesh_file(hull)  # the file of the po and Sionna backends' hull
    backend, backend_notes = backend_spec(cfg, dict(radar=radar, scatterers=scat, sea=sea, scene=cfg.scene,
                                                    hull_mesh=hull_path, particulars=part))
    notices += backend_notes
    # what the backend holds while it computes a block (the po backend's path tables: bounded by sub-blocks)
    est["paths_bytes"] = int(backend.cls.memory_bytes(backend.context, BLOCK_PULSES))
    est["memory_bytes"] += est["paths_bytes"]
    check_limits(est, npulses, window.num_bins, len(scat), len(cases))
    rao_label = {"table": f"ship.rao_table ({cfg.ship.rao_table})", "bem": "ship.rao (BEM RAOs)"}.get(
        cfg.ship.rao, "ship (closed-form RAOs)")
    motion = MotionSpec(speed=speed, chi=chi, num_frequencies=cfg.motion.num_frequencies,
                        spreading=cfg.sea.spreading, spreading_s=float(cfg.sea.spreading_s),
                        num_directions=cfg.sea.num_directions, rao_label=rao_label)
    out = cfg.outputs
    return Plan(name=cfg.name or "scenario", seed=int(cfg.seed), description=cfg.description,
                provenance=json.dumps(cfg.to_dict(), sort_keys=True), radar=radar, spectrum=spectrum,
                particulars=part, rao=rao, scatterers=scat, track=track, sea=sea, t=t, block_pulses=BLOCK_PULSES,
                window=window, reference=reference_track(radar, track, t),
                stft=stft, cases=cases, motion=motion,
                products=Products(raw_iq=bool(out.raw_iq), range_doppler=bool(out.range_doppler),
                                  figures=bool(out.figures), cpi_pulses=int(pr.cpi_pulses), range_bins=rb,
                                  figure_format=out.figure_format, figure_dpi=int(out.figure_dpi)),
                switches=Switches(motion_compensation=bool(pr.motion_compensation), noise=bool(cfg.radar.noise)),
                backend=backend, estimates=Estimates(values=est, limits=dict(LIMITS)), notices=tuple(notices),
                clutter=clutter, isar=isar)


def with_isar(cfg, overrides):
    """The scenario ``cfg`` with ISAR on and the ``isar`` keys of ``overrides`` (a mapping) changed, re-validated
    (``shipsim isar``)."""
    return cfg.override({"isar": {"enabled": True, **dict(overrides)}})


def isar_spec(cfg, npulses, radar, scat):
    """The :class:`~shipsim.pipeline.plan.IsarSpec` of the ``isar`` section (None unless ``isar.enabled``):
    seconds to pulses at the PRF, each window checked against the record of ``npulses`` (a one-line error naming
    the key); ``range_cells`` default: the ship's extent (``scat``) plus 10 m each side, in bins of the radar."""
    from ..isar.selection import fixed_window

    c = cfg.isar
    if not c.enabled:
        return None
    prf = radar.prf

    def pulses(key, seconds, lo=4):
        n = int(round(seconds * prf))
        if n < lo or n > npulses:
            raise ConfigError(f"isar.{key}: {seconds:g} s is {n} pulses at radar.prf_hz = {prf:g}; it must be "
                              f"between {lo} pulses and the record's {npulses} (duration_s)")
        return n

    win = pulses("window_s", c.window_s) if c.selection != "max_contrast" else 0
    lo = hi = 0
    if c.selection == "max_contrast":
        if c.min_window_s > c.max_window_s:
            raise ConfigError(f"isar.min_window_s: must be <= isar.max_window_s ({c.max_window_s:g}), got "
                              f"{c.min_window_s:g}")
        lo, hi = pulses("min_window_s", c.min_window_s), pulses("max_window_s", c.max_window_s)
    start = 0
    if c.selection == "fixed":
        s0 = c.start_s if c.start_s is not None else (npulses - win) / 2 / prf
        start = _as_config_error("isar", fixed_window, s0, win / prf, prf, npulses)[0]
    hop = int(round((c.hop_s if c.hop_s is not None else c.window_s) * prf))
    if c.selection == "sequence" and hop < 1:
        raise ConfigError(f"isar.hop_s: must be at least one pulse (1 / radar.prf_hz), got {c.hop_s:g}")
    rid = pulses("rid_window_s", c.rid_window_s) if c.formation != "range_doppler" else 0
    reach = float(np.max(np.linalg.norm(scat.positions, axis=1)))
    cells = c.range_cells if c.range_cells is not None else int(math.ceil(2 * (reach + 10.0) / radar.bin_spacing))
    return IsarSpec(selection=c.selection, window_pulses=win, min_pulses=lo, max_pulses=hi, start_pulse=start,
                    hop_pulses=max(hop, 1), max_windows=int(c.max_windows), min_spread=float(c.min_spread),
                    weight_spread=bool(c.weight_spread), max_variation=float(c.max_variation),
                    range_alignment=c.range_alignment, autofocus=c.autofocus, formation=c.formation,
                    window=c.window, rid_pulses=rid, doppler_bins=c.doppler_bins, range_cells=int(cells),
                    bin_spacing=float(radar.bin_spacing), prf=float(prf))


def build_motion(plan, rng=None):
    """The frozen random sea seen by the ship: :class:`shipsim.motion.synthesis.MotionModel` for every DOF any
    case uses (one model; each case enables its own DOFs). ``rng``: the run's ``motion`` stream (default: a
    fresh one from the plan's seed)."""
    from ..motion.synthesis import synthesize_motion

    m = plan.motion
    rng = rng if rng is not None else streams(plan.seed)["motion"]
    model = _as_config_error("motion", synthesize_motion, plan.spectrum, plan.rao, m.speed, m.chi, dofs=plan.dofs,
                             num_frequencies=m.num_frequencies, spreading=m.spreading, spreading_s=m.spreading_s,
                             num_directions=m.num_directions, rng=rng)
    if not (np.all(np.isfinite(model.coef)) and np.all(np.isfinite(model.omega_e))):
        raise ConfigError(f"{m.rao_label}: the motion model is not finite for this sea (sea.hs_m / sea.sea_state, "
                          f"sea.spreading_s): check the RAO amplitudes and the sea")
    return model


def build_backend(plan):
    """The run's backend, built once (the registry's class, from the plan's
    :class:`~shipsim.backends.base.BackendContext`)."""
    return plan.backend.build()


def sea_inputs(resolved):
    """The sea figure's inputs from a stored resolved scenario (a dict, as in a result file's provenance):
    (spectrum, RAOs, ship speed [m/s], encounter angle chi [rad])."""
    from ..config import validate

    sc = validate({k: v for k, v in resolved.items() if k not in ("cases",)})
    return (build_spectrum(sc.sea), build_ship(sc.ship, sc.scene)[1], *speed_and_encounter_angle(sc))
