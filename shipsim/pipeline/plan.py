"""The typed plan of a run: what the build stage computes once from a scenario, in SI, for every later stage.

:func:`shipsim.pipeline.build.plan` is the only code that reads a :class:`shipsim.config.Scenario`; it fills a
:class:`Plan` (keyword-built, frozen dataclasses, angles in [rad], speeds in [m/s], times in [s]), and simulate,
process, the clutter source, every backend, the result writer, the figures and the sweep read only that. The
resolved scenario travels as provenance (:attr:`Plan.provenance`, JSON, stored in the result file).

Arrays inside a frozen plan are made read-only, so a stage cannot change what the next one reads.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Callable, Mapping, Optional, Union

import numpy as np

from ..backends.base import BLOCK_PULSES  # noqa: F401 - re-exported: the run's block size, the backend seam's
from ..constants import C0
from ..frozen import freeze, frozen_array

if TYPE_CHECKING:  # the plan's types, imported for annotations only (import shipsim stays light)
    from ..backends.base import Backend, BackendContext, SeaSurface
    from ..clutter.source import ClutterCells
    from ..motion.rao import ShipParticulars
    from ..radar.radar import Radar
    from ..sea.spectra import WaveSpectrum
    from ..ship.kinematics import ShipTrack
    from ..ship.scatterers import ScattererSet

#: random streams of a run, spawned in this order from SeedSequence(seed)
STREAMS = ("motion", "noise", "mesh", "clutter")


def streams(seed):
    """Named, independent random generators from the scenario seed (bit-reproducible): dict name ->
    ``numpy.random.Generator``, a fresh set on every call."""
    ss = np.random.SeedSequence(int(seed))
    return {name: np.random.Generator(np.random.PCG64(s)) for name, s in zip(STREAMS, ss.spawn(len(STREAMS)))}


@dataclass(frozen=True, kw_only=True)
class RangeWindow:
    """The receive window: delay of bin 0 of the first block ``tau0`` [s], ``num_bins``, bin spacing ``spacing``
    [m] (one-way, = c / (2 fs)); ``shift`` [num_blocks] int: the gate of block b starts ``shift[b]`` bins later
    (all zero for a fixed window). ``ranges`` [m] [num_bins]: one-way range of each bin of the first block; bin k
    of pulse p is at ``ranges[k] + offset(p)``."""

    tau0: float
    num_bins: int
    spacing: float
    shift: np.ndarray = field(default_factory=lambda: frozen_array(np.zeros(1, np.int64)))

    def __post_init__(self):
        object.__setattr__(self, "shift", frozen_array(self.shift, np.int64))

    @property
    def ranges(self):
        return self.tau0 * C0 / 2 + np.arange(self.num_bins) * self.spacing

    @property
    def moving(self):
        """True when the gate follows the track (some block is shifted)."""
        return bool(np.any(self.shift != 0))

    def block_tau0(self, b, fs):
        """Delay of bin 0 in block ``b`` [s]; ``fs`` the sampling rate [Hz] (one bin = 1 / fs)."""
        return self.tau0 + int(self.shift[min(b, self.shift.size - 1)]) / fs

    def block_shift(self, b):
        """Gate shift of block ``b`` [bins]."""
        return int(self.shift[min(b, self.shift.size - 1)])

    def offsets(self, npulses, block=BLOCK_PULSES):
        """Range offset of the gate on every pulse [m] [npulses] (blocks of ``block`` pulses)."""
        b = np.minimum(np.arange(npulses) // block, self.shift.size - 1)
        return self.shift[b] * self.spacing


def stft_parameters(length, hop, nfft, npulses):
    """(length, hop, nfft) [pulses] of the spectrogram, clipped to a record of ``npulses``; ``nfft`` None: the
    window length."""
    length = min(int(length), int(npulses))
    hop = min(int(hop), length)
    nfft = max(int(nfft or length), length)
    return length, hop, nfft


@dataclass(frozen=True, kw_only=True)
class StftGeometry:
    """The micro-Doppler spectrogram's geometry: ``window`` name, ``length``, ``hop`` and ``nfft`` [pulses]
    (clipped to the record), and its axes ``doppler`` [Hz] [F] ascending and ``frames`` (frame-centre times [s]
    [T]), exactly those :func:`shipsim.radar.processing.spectrogram` returns for this record. ``auto``: the window
    was chosen by the rule of ``processing.spectrogram_length: auto``; ``rule`` its details (a JSON-able dict,
    :func:`shipsim.pipeline.build.stft_window_rule`), None for a window the scenario gives."""

    window: str
    length: int
    hop: int
    nfft: int
    doppler: np.ndarray
    frames: np.ndarray
    auto: bool = False
    rule: Optional[Mapping] = None

    def __post_init__(self):
        object.__setattr__(self, "doppler", frozen_array(self.doppler, float))
        object.__setattr__(self, "frames", frozen_array(self.frames, float))
        object.__setattr__(self, "rule", None if self.rule is None else freeze(self.rule))

    @property
    def cells(self):
        """Cells of one spectrogram [-] (frames x Doppler bins)."""
        return int(self.doppler.size * self.frames.size)


@dataclass(frozen=True, kw_only=True)
class ReferenceTrack:
    """The ship's mean-track reference point seen from the radar: ``two_way_length`` [m] [P] and its bulk Doppler
    ``bulk_doppler`` [Hz] [P] (-(2/lambda) dR/dt of the reference point)."""

    two_way_length: np.ndarray
    bulk_doppler: np.ndarray

    def __post_init__(self):
        object.__setattr__(self, "two_way_length", frozen_array(self.two_way_length, float))
        object.__setattr__(self, "bulk_doppler", frozen_array(self.bulk_doppler, float))


@dataclass(frozen=True, kw_only=True)
class CaseSpec:
    """One case of the run: its ``name`` and the DOFs it enables (in :data:`shipsim.choices.DOFS` order)."""

    name: str
    dofs: tuple[str, ...]


@dataclass(frozen=True, kw_only=True)
class MotionSpec:
    """The frozen random sea the ship sees: ``speed`` [m/s] through the water, ``chi`` encounter angle of the
    waves [rad] (docs/conventions.md), ``num_frequencies`` components per direction, ``spreading`` kind,
    ``spreading_s`` exponent [-], ``num_directions``; ``rao_label`` names the RAO source in errors."""

    speed: float
    chi: float
    num_frequencies: int
    spreading: str
    spreading_s: float
    num_directions: int
    rao_label: str


@dataclass(frozen=True, kw_only=True)
class Products:
    """What the run computes and keeps: ``raw_iq`` (raw fast-time IQ), ``range_doppler`` (the map of the first
    ``cpi_pulses`` pulses), ``figures`` (the command line draws them), ``range_bins`` ('sum', 'incoherent' or a
    bin index: the slow-time signal of the spectrogram), ``figure_format`` ('png', 'pdf', 'svg') and
    ``figure_dpi`` [dots per inch] of the figures."""

    raw_iq: bool
    range_doppler: bool
    figures: bool
    cpi_pulses: int
    range_bins: Union[str, int]
    figure_format: str = "png"
    figure_dpi: int = 150


@dataclass(frozen=True, kw_only=True)
class Switches:
    """Processing switches: ``motion_compensation`` (remove the reference track's phase history and bulk
    Doppler), ``noise`` (thermal noise)."""

    motion_compensation: bool
    noise: bool


@dataclass(frozen=True, kw_only=True)
class IsarSpec:
    """The ISAR product (the scenario's ``isar:`` section, in pulses): ``selection`` ('max_contrast', 'motion',
    'fixed', 'sequence'); ``window_pulses``, ``min_pulses``, ``max_pulses`` (the max_contrast search),
    ``start_pulse`` (fixed), ``hop_pulses`` (sequence), ``max_windows``; ``min_spread`` [-] and ``weight_spread``
    (the max_contrast search's Doppler-spread rule); ``max_variation`` [-] (motion rule);
    ``range_alignment``, ``autofocus``, ``formation``, ``window`` (taper); ``rid_pulses`` (stft / spwvd window);
    ``doppler_bins`` (None: 2x the window, at most 4096); ``range_cells`` of an image about the mean track;
    ``bin_spacing`` [m] and ``prf`` [Hz] of the run, from which the images' axes follow."""

    selection: str
    window_pulses: int
    min_pulses: int
    max_pulses: int
    start_pulse: int
    hop_pulses: int
    max_windows: int
    min_spread: float
    weight_spread: bool
    max_variation: float
    range_alignment: str
    autofocus: str
    formation: str
    window: str
    rid_pulses: int
    doppler_bins: Optional[int]
    range_cells: int
    #: the run's range-bin spacing [m] and PRF [Hz] (the images' axes: :attr:`range_axis`, :attr:`doppler_axis`)
    bin_spacing: float
    prf: float

    @property
    def range_axis(self):
        """Range axis [m] [range_cells] of every image, about the mean track
        (:func:`shipsim.isar.product.range_axis`)."""
        from ..isar.product import range_axis

        return range_axis(self.range_cells, self.bin_spacing)

    @property
    def doppler_axis(self):
        """Doppler axis [Hz] of every image, ascending (:func:`shipsim.isar.product.doppler_bins` bins at the
        PRF)."""
        from ..isar.formation import doppler_axis
        from ..isar.product import doppler_bins

        return doppler_axis(doppler_bins(self), self.prf)


@dataclass(frozen=True, kw_only=True)
class BackendSpec:
    """The backend of the run: its registry ``name``, class ``cls`` (:class:`shipsim.backends.base.Backend`),
    and the ``context`` it is built from (its typed options in ``context.options``)."""

    name: str
    cls: type
    context: "BackendContext"

    def build(self) -> "Backend":
        """The backend instance (built once per run)."""
        return self.cls(self.context)


@dataclass(frozen=True, kw_only=True)
class Estimates:
    """Work and memory of the run (docs/errors.md): bytes [B] and counts [-] by name, and the limits they were
    checked against."""

    values: Mapping[str, float]
    limits: Mapping[str, float]

    def __post_init__(self):
        object.__setattr__(self, "values", freeze(self.values))
        object.__setattr__(self, "limits", freeze(self.limits))

    def __getitem__(self, key):
        return self.values[key]


@dataclass(frozen=True, kw_only=True)
class Plan:
    """Everything a run needs, computed once by :func:`shipsim.pipeline.build.plan` (module docstring).

    Identity: ``name``, ``seed``, ``provenance`` (the resolved scenario as JSON), ``description``.
    Physics objects: ``radar`` (:class:`~shipsim.radar.radar.Radar`), ``spectrum``
    (:class:`~shipsim.sea.spectra.WaveSpectrum`), ``particulars`` (:class:`~shipsim.motion.rao.ShipParticulars`),
    ``rao`` (a callable ``rao(omega, chi, speed) -> {dof: complex}``), ``scatterers``
    (:class:`~shipsim.ship.scatterers.ScattererSet`, body frame), ``track`` (:class:`~shipsim.ship.kinematics.ShipTrack`),
    ``sea`` (:class:`~shipsim.backends.base.SeaSurface`), ``clutter`` (:class:`~shipsim.clutter.source.ClutterCells`
    or None). Time and geometry: ``t`` pulse times [s] [P], ``block_pulses``, ``window``
    (:class:`RangeWindow`), ``reference`` (:class:`ReferenceTrack`), ``stft`` (:class:`StftGeometry`).
    What to do: ``cases``, ``motion`` (:class:`MotionSpec`), ``products``, ``switches``, ``backend``
    (:class:`BackendSpec`), ``isar`` (:class:`IsarSpec` or None). And ``estimates`` and ``notices`` (one-line
    messages for the user)."""

    name: str
    seed: int
    description: str
    provenance: str
    radar: "Radar"
    spectrum: "WaveSpectrum"
    particulars: "ShipParticulars"
    rao: Callable
    scatterers: "ScattererSet"
    track: "ShipTrack"
    sea: "SeaSurface"
    t: np.ndarray
    block_pulses: int
    window: RangeWindow
    reference: ReferenceTrack
    stft: StftGeometry
    cases: tuple[CaseSpec, ...]
    motion: MotionSpec
    products: Products
    switches: Switches
    backend: BackendSpec
    estimates: Estimates
    notices: tuple[str, ...] = ()
    clutter: Optional["ClutterCells"] = None
    #: the ISAR product (:class:`IsarSpec`), None when the scenario does not ask for it
    isar: Optional[IsarSpec] = None

    def __post_init__(self):
        object.__setattr__(self, "t", frozen_array(self.t, float))

    @property
    def num_pulses(self):
        """Pulses of the run [-]."""
        return int(self.t.size)

    @property
    def num_blocks(self):
        """Blocks of :attr:`block_pulses` pulses [-]."""
        return -(-self.num_pulses // self.block_pulses)

    @property
    def dofs(self):
        """Union of the cases' DOFs, in DOFS order."""
        from ..choices import DOFS

        return tuple(d for d in DOFS if any(d in c.dofs for c in self.cases))

    @property
    def case_names(self):
        return [c.name for c in self.cases]

    @property
    def cpi_pulses(self):
        """Pulses of the range-Doppler map's coherent interval, clipped to the record [-]."""
        return min(self.products.cpi_pulses, self.num_pulses)

    @property
    def course(self):
        """Ship course [rad] (docs/conventions.md)."""
        return float(self.track.course)

    @property
    def wave_direction(self):
        """Direction the waves travel to [rad], earth frame: course + pi - chi (docs/conventions.md)."""
        return math.remainder(self.track.course + math.pi - self.motion.chi, 2 * math.pi)
