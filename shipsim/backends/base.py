"""The propagation seam: what a backend is given, what it returns, and the rules applied once after any backend.

A backend is built once per run from a :class:`BackendContext` (plain typed parameters, no config mapping) and then
maps each block of ship poses (:class:`PoseBlock`) to a :class:`shipsim.paths.PathTable`. It computes the physics
of its propagation model only; :func:`apply_rules` then applies, identically for every backend:

* the aspect-dependent RCS lobe of each scattering point (:meth:`ScattererSet.aspect_factor`), on the virtual
  sources of the path's two legs (``PathTable.source_in`` / ``source_out``; the radar for a direct path);
* the waterline: in a still sea a point below the sea surface (earth z < 0) returns nothing (gain 0, Doppler NaN);
  in waves (``PoseBlock.wave_elevation``, the run's own wave field at the points) its gain is multiplied by the
  probability that it is dry, Phi(h / sigma_w) of its height h above the local surface (:func:`waterline_factor`,
  docs/models.md "Waterline");
* with ``sea.roughness`` (not 'none'), the rough-sea factor of each sea bounce (:mod:`shipsim.clutter.roughness`).

Window culling (paths that cannot reach the receive window) is done by the simulate stage. A backend is a subclass
of :class:`Backend`: every hook is declared there with a no-op default, so a backend overrides only what it has.
It is named in :mod:`shipsim.backends.registry` (built-ins), by :func:`shipsim.backends.registry.register`, or by
an installed package's ``shipsim.backends`` entry point (docs/architecture.md has a worked example).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import TYPE_CHECKING, ClassVar, Mapping, Optional

import numpy as np

if TYPE_CHECKING:  # annotations only (import shipsim stays light)
    from pydantic import BaseModel

    from ..clutter.spectrum import WaveField
    from ..motion.rao import ShipParticulars
    from ..radar.radar import Radar
    from ..ship.scatterers import ScattererSet


#: pulses per block of path computation and echo synthesis, the most a :class:`PoseBlock` holds (a fixed property
#: of the run: results do not depend on the number of threads; the plan's ``block_pulses``)
BLOCK_PULSES = 1000


@dataclass(frozen=True)
class SeaSurface:
    """The calm sea plane z = 0 as a reflector.

    ``reflect``: whether it reflects at all; ``permittivity``: complex relative permittivity (exp(+j omega t):
    Im <= 0) at the carrier; ``temperature_c`` [degC], ``salinity_psu`` [psu] when it is ITU-R P.527 sea water
    (``explicit`` False), else the explicit ``permittivity`` and ``conductivity_s_m`` [S/m] of the config;
    ``polarization`` 'V' or 'H'."""

    reflect: bool = False
    permittivity: complex = complex(70.0, -40.0)
    explicit: bool = False
    permittivity_real: Optional[float] = None
    conductivity_s_m: Optional[float] = None
    temperature_c: float = 20.0
    salinity_psu: float = 35.0
    polarization: str = "V"
    #: rough-sea factor of the coherent reflection ('none', 'ament', 'miller_brown'), rms height sigma_h = Hs / 4
    #: [m] and the wavelength [m] it is evaluated at (:func:`shipsim.clutter.roughness.apply_roughness`)
    roughness: str = "none"
    sigma_h: float = 0.0
    wavelength: float = 0.1

    @staticmethod
    def image(point):
        """Mirror image of ``point`` [..., 3] [m] in the sea plane z = 0."""
        return np.asarray(point, float) * np.array([1.0, 1.0, -1.0])

    def permittivity_at(self, frequency):
        """Complex relative permittivity of this sea at ``frequency`` [Hz] (another carrier than the run's): the
        config's explicit permittivity and conductivity, or ITU-R P.527 sea water of its temperature and salinity
        (:func:`shipsim.sea.water.sea_permittivity`, the one rule)."""
        from ..sea.water import sea_permittivity

        return sea_permittivity(float(frequency), self.permittivity_real if self.explicit else None,
                                self.conductivity_s_m, self.temperature_c, self.salinity_psu)

    @staticmethod
    def specular_point(a, b):
        """The specular point [..., 3] [m] on the sea plane z = 0 of the flat-sea path between ``a`` [..., 3] [m]
        (e.g. the radar) and ``b`` [..., 3] [m] (e.g. a scatterer), both above the sea: where the line from
        ``b`` to the image of ``a`` crosses z = 0, b + (a' - b) z_b / (z_b + z_a). The fraction is clipped to
        [0, 1] (``b`` on or below the water: ``b`` itself)."""
        a = np.asarray(a, float)
        b = np.asarray(b, float)
        z = b[..., 2]
        f = np.clip(z / np.maximum(z + a[..., 2], 1e-9), 0.0, 1.0)
        return b + (SeaSurface.image(a) - b) * f[..., None]


@dataclass(frozen=True, kw_only=True)
class BackendContext:
    """Everything a backend is built from (keyword-built, frozen). ``radar``: :class:`shipsim.radar.radar.Radar`;
    ``scatterers``: :class:`shipsim.ship.scatterers.ScattererSet` (body frame, read-only); ``sea``:
    :class:`SeaSurface`; ``scene``: Mitsuba XML scene path or None; ``hull_mesh``: hull mesh path or None;
    ``options``: the backend's own typed options (its ``options_model``, a frozen pydantic model, e.g.
    :class:`shipsim.config.Sionna`) or None; ``particulars``: ship particulars or None."""

    radar: "Radar"
    scatterers: "ScattererSet"
    sea: SeaSurface = field(default_factory=SeaSurface)
    scene: Optional[str] = None
    hull_mesh: Optional[str] = None
    options: Optional["BaseModel"] = None
    particulars: Optional["ShipParticulars"] = None


@dataclass(frozen=True)
class PoseBlock:
    """Ship poses for a block of pulses. ``t`` [s] [P]; ``positions`` [m] and ``velocities`` [m/s] of the
    scattering points, earth frame, [P, N, 3]; ``reference`` [m] and ``reference_velocity`` [m/s] of the ship's
    reference point [P, 3]; ``rotation`` body-to-earth [P, 3, 3]; ``angular_velocity`` [rad/s] earth frame
    [P, 3] or None (the simulate stage gives it; a backend that needs it and gets None recovers it from the
    points' velocities, :func:`angular_velocity_of`)."""

    t: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    reference: np.ndarray
    reference_velocity: np.ndarray
    rotation: np.ndarray
    angular_velocity: Optional[np.ndarray] = None
    #: wave elevation [m] [P, N] of the run's wave field at the scattering points (earth x, y of ``positions``),
    #: None in a still sea, ``-inf`` for a point that stays so far above the water over the block that its
    #: waterline factor is exactly 1 (:meth:`shipsim.clutter.spectrum.WaveField.elevation_near`: not computed;
    #: a point's column is then ``-inf`` on every pulse of the block, and the rules skip it);
    #: ``waterline_sigma`` [m] the spread of the water line about it (:func:`waterline_factor`)
    wave_elevation: Optional[np.ndarray] = None
    waterline_sigma: float = 0.0
    #: the sea surface of the block (:class:`WaveSurface`: elevation at any earth points at the block's times), None
    #: in a still sea; a mesh backend clips its facets at it
    sea_surface: Optional["WaveSurface"] = None

    @property
    def num_pulses(self):
        return self.positions.shape[0]

    def pulses(self, a, b):
        """The sub-block of pulses ``a``:``b`` (views of this block's arrays; the sea surface at their times)."""
        def cut(x):
            return None if x is None else x[a:b]
        sea = self.sea_surface
        if sea is not None:
            sea = dataclasses.replace(sea, t=sea.t[a:b])
        return PoseBlock(self.t[a:b], self.positions[a:b], self.velocities[a:b], self.reference[a:b],
                         self.reference_velocity[a:b], self.rotation[a:b], cut(self.angular_velocity),
                         cut(self.wave_elevation), self.waterline_sigma, sea)


#: spread of the water line on the hull about the undisturbed wave elevation, as a fraction of the rms wave
#: elevation (docs/models.md "Waterline": an estimate of what the incident-wave elevation leaves out -- the hull's
#: diffracted and radiated waves, run-up and the short waves the synthesis does not resolve)
WATERLINE_SPREAD = 0.25


@dataclass(frozen=True)
class WaveSurface:
    """The sea surface of one block of pulses: ``waves`` (:class:`shipsim.clutter.spectrum.WaveField`, the run's
    own wave components), ``t`` [s] [P] the block's pulse times, ``sigma`` [m] the water line's spread
    (:func:`waterline_factor`)."""

    waves: "WaveField"
    t: np.ndarray
    sigma: float

    def elevation(self, x, y):
        """Wave elevation [m] [P, M] at earth points (``x``, ``y``) [m] [P, M], one row per pulse of the block."""
        return self.waves.elevation(self.t, x, y)


def waterline_factor(h, sigma):
    """The factor [-] (same shape as ``h``) by which a point ``h`` [m] above the local sea surface scatters:
    ``sigma`` [m] 0 (a still sea): 1 for h >= 0, 0 below (the hard rule); sigma > 0: the probability that the point
    is dry when the water line is Gaussian about the wave elevation with standard deviation sigma,
    Phi(h / sigma) = erfc(-h / (sigma sqrt 2)) / 2 (the coherent mean of its echo), 0 below -8 sigma."""
    h = np.asarray(h, float)
    if sigma <= 0:
        return (h >= 0.0).astype(float)
    from ._waterline import phi_kernel  # math.erfc in one compiled loop

    flat = np.ascontiguousarray(h).reshape(-1)
    return phi_kernel(flat, float(sigma), np.empty_like(flat)).reshape(h.shape)


class Backend:
    """A propagation backend: built once per run (``Backend(context)``, a :class:`BackendContext`), then
    :meth:`paths` per block of poses. Subclasses set the class attributes and override :meth:`paths`; every other
    hook has a no-op default.

    Class attributes (checked by :func:`shipsim.backends.registry.register`):

    * ``name`` -- the name a scenario gives as ``backend:`` (lower case, digits, ``_``);
    * ``description`` -- one line for ``shipsim backends``;
    * ``options_model`` -- the pydantic model of its options (a scenario section of its name for the built-ins,
      ``backend_options:`` for a plug-in), or None when it takes none; the builder validates the options and
      passes the typed instance as ``context.options``;
    * ``requires`` -- modules it imports (``("sionna.rt",)``): :meth:`available` says whether they are here;
    * ``progress_within_blocks`` -- True when a block takes long enough that the backend reports progress inside
      it through the callback of :meth:`set_progress`.
    """

    name: ClassVar[str] = ""
    description: ClassVar[str] = ""
    options_model: ClassVar[Optional[type]] = None
    requires: ClassVar[tuple] = ()
    progress_within_blocks: ClassVar[bool] = False
    #: run statistics (counts [-], times [s]) a backend may keep as an instance dict; reported in the run's info
    stats: Mapping = MappingProxyType({})

    def __init__(self, context: BackendContext):
        self.context = context

    @classmethod
    def check(cls, context: BackendContext) -> None:
        """Plan-time checks (``shipsim validate``, before the first pulse): raise
        :class:`shipsim.errors.ConfigError` to refuse; a warning becomes one of the run's notices. No-op."""
        return None

    @classmethod
    def memory_bytes(cls, context: BackendContext, block_pulses: int) -> int:
        """Memory [bytes] the backend holds at most while it computes one block of ``block_pulses`` pulses (its
        path tables and working arrays), for the run's estimate. Default: 0 (a few paths per scatterer, counted
        with the echoes)."""
        return 0

    @classmethod
    def available(cls):
        """(True, '') when every module of ``requires`` can be imported here, else (False, why) -- found without
        importing them."""
        for mod in cls.requires:
            if not module_found(mod):
                return False, f"needs the module {mod!r}"
        return True, ""

    def paths(self, block: PoseBlock):
        """Paths of the block: :class:`shipsim.paths.PathTable` [num_pulses, num_paths], gains without the
        aspect lobe and the below-sea mask (applied by :func:`apply_rules`)."""
        raise NotImplementedError(f"backend {self.name!r} does not define paths()")

    def path_blocks(self, block: PoseBlock):
        """The block's paths as consecutive sub-blocks of its pulses: (start, stop, :class:`shipsim.paths.PathTable`
        of pulses start:stop), the same columns in each, each pulse's paths those :meth:`paths` gives it. A
        backend whose block table is large (``po``) splits it to bound its memory; default: the whole block."""
        yield 0, block.num_pulses, self.paths(block)

    def set_progress(self, callback) -> None:
        """``callback(pulses)``: report pulses done within a block (only a backend with
        ``progress_within_blocks``). No-op."""
        return None


def module_found(name):
    """Whether the module ``name`` (dotted: ``"sionna.rt"``) can be imported here, found on the import path
    without importing it or its packages (``importlib.util.find_spec`` of a dotted name imports the packages
    above it: Sionna's took about 2 s). Below a package not imported yet it looks in the package's folders only:
    a submodule that a package's ``__init__`` adds at import (a grown ``__path__``, a meta-path finder of its own)
    is not seen until that package is imported."""
    import importlib.machinery
    import importlib.util
    import sys

    if name in sys.modules:
        return sys.modules[name] is not None
    parent = name.rpartition(".")[0]
    if parent and sys.modules.get(parent) is not None:  # its package already imported: asking costs nothing
        try:
            return importlib.util.find_spec(name) is not None
        except (ImportError, ValueError):
            return False
    first, *rest = name.split(".")
    try:
        spec = importlib.util.find_spec(first)
    except (ImportError, ValueError):
        return False
    for part in rest:
        if spec is None or not spec.submodule_search_locations:
            return False
        spec = importlib.machinery.PathFinder.find_spec(part, list(spec.submodule_search_locations))
    return spec is not None


def angular_velocity_of(block):
    """Earth-frame angular velocity [rad/s] [P, 3] of a rigid block: ``block.angular_velocity``, else the least-
    squares solution of v_i - v_ref = omega x (r_i - r_ref) over its points (0 where they cannot fix it: fewer
    than two points off a line through the reference point)."""
    if block.angular_velocity is not None:
        return np.asarray(block.angular_velocity, float)
    r = block.positions - block.reference[:, None, :]
    u = block.velocities - block.reference_velocity[:, None, :]
    rr = np.einsum("pni,pni->pn", r, r)
    M = rr.sum(axis=1)[:, None, None] * np.eye(3)[None] - np.einsum("pni,pnj->pij", r, r)
    b = np.cross(r, u).sum(axis=1)
    out = np.zeros_like(b)
    ok = np.abs(np.linalg.det(M)) > 1e-9 * np.maximum(rr.sum(axis=1), 1e-300) ** 3
    if ok.any():
        out[ok] = np.linalg.solve(M[ok], b[ok][..., None])[..., 0]
    return out


def apply_rules(paths, block, scatterers, radar_position, sea=None):
    """The rules shared by every backend (module docstring), applied in place to ``paths``; returns it.
    ``sea``: the run's :class:`SeaSurface`; with a ``roughness`` model its coherent factor scales every sea
    bounce of a point path (one place for the image-method and Sionna backends). Paths with ``scatterer`` -1 (no
    point of the set: a mesh backend's) are left to their backend, the rough-sea factor included."""
    idx = np.asarray(paths.scatterer)
    own = idx >= 0
    if not own.all():
        if own.any():
            sub = paths.select(own)
            _point_rules(sub, block, scatterers, radar_position, sea)
            paths.gain[:, own] = sub.gain
        paths.doppler = np.where(paths.gain != 0, paths.doppler, np.nan)
        return paths
    return _point_rules(paths, block, scatterers, radar_position, sea)


def _point_rules(paths, block, scatterers, radar_position, sea=None):
    rp = np.asarray(radar_position, float)
    if sea is not None and sea.reflect and sea.roughness != "none":
        from ..clutter.roughness import apply_roughness

        apply_roughness(paths, sea, rp, block.positions)
    idx = np.asarray(paths.scatterer)
    if scatterers.aspect_dependent:
        vin = rp if paths.source_in is None else paths.source_in
        vout = rp if paths.source_out is None else paths.source_out
        f = scatterers.aspect_factor(block.rotation, block.positions, vin, vout, idx, columns=idx)
        paths.gain = paths.gain * f
    if block.wave_elevation is None:  # a still sea: the calm plane z = 0, a hard rule
        below = block.positions[:, :, 2][:, idx] < 0.0  # gather heights only: [P, num_paths]
        if below.any():
            paths.gain = np.where(below, 0.0, paths.gain)
    else:  # waves: the probability that the point is dry above the local surface
        # only the paths of points near the water: the others' elevation is -inf on every pulse of the block
        # (WaveField.elevation_near), their factor exactly 1; a NaN goes through the factor as before
        near = ~np.isneginf(block.wave_elevation[0])[idx] if block.num_pulses else np.zeros(idx.size, bool)
        if near.any():
            pts = idx[near]
            f = waterline_factor(block.positions[:, pts, 2] - block.wave_elevation[:, pts], block.waterline_sigma)
            gain = np.array(paths.gain)
            gain[:, near] *= f
            paths.gain = gain
    paths.doppler = np.where(paths.gain != 0, paths.doppler, np.nan)
    return paths
