"""Named choices shared by the configuration models and the physics modules (defined once, here).

Each choice is a ``Literal`` type (what the typed config declares; pydantic refuses anything else and the message
lists the allowed strings) and a tuple of the same strings derived from it with :func:`typing.get_args` (what the
physics function that takes the same parameter checks against). Only :mod:`typing` is imported here.
"""

from typing import Literal, get_args

#: a degree of freedom; every [6, ...] motion array is in the order of DOFS (docs/conventions.md)
Dof = Literal["surge", "sway", "heave", "roll", "pitch", "yaw"]
#: wave spectra (shipsim.sea.spectra)
SpectrumKind = Literal["ittc", "bretschneider", "jonswap"]
#: directional spreading functions (shipsim.sea.spreading)
SpreadingKind = Literal["none", "cos2s", "cos2"]
#: rough-sea factors on the coherent sea reflection
RoughnessKind = Literal["none", "ament", "miller_brown"]
#: sea clutter: off, or a mean-reflectivity model (shipsim.clutter)
ClutterKind = Literal["off", "nrl", "git", "hybrid"]
#: earth of the clutter geometry: flat, or the 4/3 effective radius of standard refraction
EarthModel = Literal["flat", "4/3"]
#: transmit and receive polarisation
Polarization = Literal["V", "H"]
#: range-compression tapers (shipsim.radar.waveform)
PulseWindow = Literal["rect", "hann", "hamming", "blackman", "taylor", "blackmanharris"]
#: spectrogram windows (shipsim.radar.processing)
StftWindow = Literal["hann", "hamming", "blackman", "boxcar", "gaussian"]
#: file formats of the figures (shipsim.plotting): PNG raster, PDF and SVG vector
FigureFormat = Literal["png", "pdf", "svg"]
#: slow-time signal from the range bins, besides a bin index (shipsim.radar.processing)
RangeBinMode = Literal["sum", "incoherent"]
#: Sionna re-trace schedules (shipsim.backends.retrace)
RetraceMode = Literal["every", "fixed", "adaptive"]
#: Sionna path-length modes
LengthMode = Literal["float64", "float32"]
#: Sionna flat-sea paths: analytic specular points with ray-cast legs, or Sionna's own sampled search
SeaPathMode = Literal["analytic", "traced"]
#: receive-window modes: follow the ship's mean track block by block, one fixed window, or auto
RangeGate = Literal["auto", "track", "fixed"]
#: hull materials of the PO backend (shipsim.em.po)
PoMaterial = Literal["pec", "fresnel"]
#: a PO facet's response across the band (shipsim.em.po_wideband): one path at its centroid, or range strips
PoFacetResponse = Literal["auto", "centroid", "range_strips"]
#: where the PO backend's shadow rays are traced: Mitsuba/Dr.Jit's LLVM (CPU) or CUDA variant, or CUDA when there
PoDevice = Literal["cpu", "cuda", "auto"]
#: built-in ships
ShipModel = Literal["lcu1610"]
#: loadings of the LCU 1610 (shipsim.ship.model.lcu1610)
Loading = Literal["full", "light"]
#: parametric hull forms (shipsim.ship.model.parametric)
HullForm = Literal["lcu1610", "box", "wigley", "s175", "parametric"]
SectionForm = Literal["box", "vee"]
BowForm = Literal["raked", "square"]
SternForm = Literal["transom", "raked"]
#: sources of the RAOs: BEM from the hull mesh (shipped table for the default ship), closed form, a CSV table
RaoSource = Literal["bem", "closed_form", "table"]
#: ISAR slow-time tapers (shipsim.isar.formation)
IsarWindow = Literal["rect", "hann", "hamming", "blackman", "blackmanharris", "taylor"]
#: ISAR image formation: range-Doppler (FFT over the window) or range-instantaneous-Doppler (STFT, SPWVD)
IsarFormation = Literal["range_doppler", "stft", "spwvd"]
#: ISAR range alignment: from the data (envelope correlation, minimum entropy), the truth, or none
IsarAlignment = Literal["correlation", "entropy", "ideal", "none"]
#: ISAR phase autofocus: from the data (dominant scatterer, phase gradient, minimum entropy), the truth, or none
IsarAutofocus = Literal["dominant", "pga", "min_entropy", "ideal", "none"]
#: ISAR imaging-time selection (shipsim.isar.selection)
IsarSelection = Literal["max_contrast", "motion", "fixed", "sequence"]
#: products a sweep keeps per member (shipsim.sweep)
SweepProduct = Literal["metrics", "spectrogram", "echo", "isar"]
#: sweep executors
SweepExecutor = Literal["auto", "serial", "local"]

DOFS = get_args(Dof)
SPECTRUM_KINDS = get_args(SpectrumKind)
SPREADING_KINDS = get_args(SpreadingKind)
ROUGHNESS_KINDS = get_args(RoughnessKind)
CLUTTER_KINDS = get_args(ClutterKind)
EARTH_MODELS = get_args(EarthModel)
POLARIZATIONS = get_args(Polarization)
PULSE_WINDOWS = get_args(PulseWindow)
STFT_WINDOWS = get_args(StftWindow)
RANGE_BIN_MODES = get_args(RangeBinMode)
RETRACE_MODES = get_args(RetraceMode)
LENGTH_MODES = get_args(LengthMode)
SEA_PATH_MODES = get_args(SeaPathMode)
RANGE_GATES = get_args(RangeGate)
PO_MATERIALS = get_args(PoMaterial)
PO_DEVICES = get_args(PoDevice)
SHIP_MODELS = get_args(ShipModel)
RAO_SOURCES = get_args(RaoSource)
ISAR_WINDOWS = get_args(IsarWindow)
ISAR_FORMATIONS = get_args(IsarFormation)
ISAR_ALIGNMENTS = get_args(IsarAlignment)
ISAR_AUTOFOCUS = get_args(IsarAutofocus)
ISAR_SELECTIONS = get_args(IsarSelection)
SWEEP_PRODUCTS = get_args(SweepProduct)
SWEEP_EXECUTORS = get_args(SweepExecutor)
FIGURE_FORMATS = get_args(FigureFormat)
