"""Scenario configuration: typed models (pydantic v2), one per section, validated with one-line errors.

A scenario is a YAML mapping. Every key is a field of one of the section models below, with its type, default,
allowed range and meaning (``docs/configuration.md`` is generated from them: ``shipsim config --reference``).
Units are in the key names (``_deg``, ``_kn``, ``_db``, ``_hz``, ``_m``, ``_s``). Validation stops at the first
problem with one line naming the key path and the value, e.g. ``radar.prf_hz: must be > 0, got -5``.

One validation language, shared with the sweep file (:mod:`shipsim.sweep.spec`):

* the leaf types below (:data:`Number`, :data:`Integer`, :data:`Flag`, :data:`Text` and their ``...OrNull``
  forms): ``Annotated`` types whose ``BeforeValidator`` refuses what pydantic's lax mode would take (a bool is not
  a number, a float is not an integer, a number is finite; YAML 1.1's ``3e9``, read as a string, is a number);
* choices: the ``Literal`` types of :mod:`shipsim.choices`; bounds: pydantic constraints (``Field(gt=0)``,
  ``le=...``) and :func:`In` for a closed range; cross-key rules: model validators;
* :func:`format_error` turns the first error of a pydantic ``ValidationError`` into the one line.

The validated :class:`Scenario` is immutable; :meth:`Scenario.override` returns a re-validated copy with some keys
changed (``{"sea.heading_deg": 90, "seed": 3}``), which is how studies and sweeps derive their runs.
Only the builders (:mod:`shipsim.pipeline.build`) read a scenario; physics functions take plain parameters.
"""

from __future__ import annotations

import copy
import math
import re
import typing
import warnings
from pathlib import Path
from typing import Annotated, Any, Literal, Optional, Union

import annotated_types
from pydantic import AfterValidator, BaseModel, BeforeValidator, ConfigDict, Field, ValidationError, field_validator, model_validator
from pydantic_core import PydanticCustomError

from .errors import ConfigError, short_repr
from .choices import (DOFS, RANGE_BIN_MODES, ClutterKind, Dof, EarthModel, LengthMode, PoDevice, PoFacetResponse,
                      PoMaterial,
                      Polarization,
                      PulseWindow, RangeBinMode, RangeGate, RaoSource, RetraceMode, RoughnessKind, SeaPathMode,
                      ShipModel, HullForm, Loading, BowForm, SternForm, SectionForm, SpectrumKind, SpreadingKind, StftWindow)
from .choices import FigureFormat, IsarAlignment, IsarAutofocus, IsarFormation, IsarSelection, IsarWindow

#: the largest seed (HDF5 and numpy both take it as a signed 64-bit attribute)
MAX_SEED = 2**63 - 1
#: most pulses of one run
MAX_PULSES = 5_000_000
#: a result name: a plain file name
NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]{0,127}$")

_UNITS = {"_deg": "deg", "_kn": "kn", "_db": "dB", "_hz": "Hz", "_m": "m", "_s": "s", "_w": "W", "_k": "K",
          "_c": "degC", "_psu": "psu", "_s_m": "S/m", "_m2": "m^2", "_m_s": "m/s"}
#: keys whose suffix is not a unit: the cos-2s spreading exponent s is dimensionless
_NO_UNIT = ("spreading_s",)


def unit_of(key):
    """Unit of a config key from its suffix ('' when dimensionless)."""
    if key.split(".")[-1] in _NO_UNIT:
        return ""
    for suf in sorted(_UNITS, key=len, reverse=True):
        if key.endswith(suf):
            return _UNITS[suf]
    return ""


class DeprecatedKeyWarning(UserWarning):
    """A scenario uses a deprecated key name (shown once per process; a UserWarning, not a DeprecationWarning,
    which Python hides outside ``__main__``: the scenario file's author is to see it)."""


#: deprecated key path -> its new name
DEPRECATED_KEYS = {"geometry.aspect_deg": "geometry.course_deg"}
_RENAMED = {**DEPRECATED_KEYS, **{new: old for old, new in DEPRECATED_KEYS.items()}}
_warned = set()


def _deprecated(path):
    """Warn, once per process, that the key ``path`` is deprecated (:data:`DEPRECATED_KEYS`)."""
    if path not in _warned:
        _warned.add(path)
        warnings.warn(f"{path} is deprecated: use {DEPRECATED_KEYS[path]} (same value and meaning)",
                      DeprecatedKeyWarning, stacklevel=2)


def fail(msg, *at):
    """Inside a validator: raise the one-line error ``msg`` for the key being validated (``at``: a further key path
    below it, e.g. a list index). A message that starts with its own key path (a cross-key rule) is shown as is."""
    raise PydanticCustomError("shipsim", "{msg}", {"msg": msg, "at": at})


_fail = fail


# -- leaf types ---------------------------------------------------------------------------------------------------
def _leaf(what, check):
    """A BeforeValidator: ``check(value)`` returns the value (converted) or None to refuse it with
    ``must be <what>, got <value>``. ``what`` names the type in messages and in docs/configuration.md."""

    def validate(value):
        out = check(value)
        if out is None:
            _fail(f"must be {what}, got {short_repr(value)}")
        return out

    validate.what = what
    return BeforeValidator(validate)


def _number(v):
    if isinstance(v, str):  # YAML 1.1 reads 3e9 (no dot) as a string
        try:
            v = float(v)
        except ValueError:
            return None
    elif isinstance(v, bool) or not isinstance(v, (int, float)):
        return None
    if not (math.isfinite(v) if isinstance(v, float) else abs(v) < 1e308):
        _fail(f"must be finite, got {short_repr(v)}")
    return v


def _integer(v):
    return v if isinstance(v, int) and not isinstance(v, bool) else None


def _flag(v):
    return v if isinstance(v, bool) else None


def _text(v):
    return v if isinstance(v, str) else None


def _list(v):
    return v if isinstance(v, list) else None


def _int_or_text(v):
    return v if isinstance(v, (int, str)) and not isinstance(v, bool) else None


#: a finite number: an int or a float (not a bool), or a string YAML 1.1 left unparsed (``3e9``)
Number = Annotated[float, _leaf("an integer or a number", _number)]
NumberOrNull = Optional[Annotated[float, _leaf("an integer or a number or null", _number)]]
#: an int (not a bool, not a float)
Integer = Annotated[int, _leaf("an integer", _integer)]
IntegerOrNull = Optional[Annotated[int, _leaf("an integer or null", _integer)]]
#: true/false only
Flag = Annotated[bool, _leaf("true/false", _flag)]
#: a string (no number is turned into one); a choice is ``Annotated[SomeLiteral, TEXT]``
TEXT = _leaf("a string", _text)
Text = Annotated[str, TEXT]
TextOrNull = Optional[Annotated[str, _leaf("a string or null", _text)]]
#: a list (its items typed by the field: ``Annotated[list[Dof], LIST]``)
LIST = _leaf("a list", _list)


def In(lo, hi):  # noqa: N802 - reads as a type annotation: Annotated[Number, In(0, 60)]
    """The closed range [lo, hi] (message ``must be in [lo, hi]``)."""
    return annotated_types.Interval(ge=lo, le=hi)


def _backend(name):
    from .backends import registry

    if not registry.known(name):
        _fail(f"must be one of {list(registry.names())}, got {short_repr(name)}")
    return name


def _range_bins(v):
    if isinstance(v, str) and v not in RANGE_BIN_MODES:
        _fail(f"must be 'sum', 'incoherent' or a bin index, got {short_repr(v)}")
    if isinstance(v, int) and v < 0:
        _fail(f"a bin index must be >= 0, got {v}")
    return v


def _mapping(what):
    def check(v):
        if v is None:
            return {}
        if not isinstance(v, (dict, BaseModel)):
            _fail(f"must be {what}, got {short_repr(v)}")
        return v

    return BeforeValidator(check)


def _options(v):
    if v is None:
        return {}
    if not isinstance(v, dict):
        _fail(f"must be a mapping of option names to values, got {short_repr(v)}")
    for k in v:
        if not isinstance(k, str):
            _fail(f"an option name must be a string, got {short_repr(k)}")
    return v


# (pydantic runs the BeforeValidators of one Annotated last to first: the type check, listed last, runs first)
Backend = Annotated[str, BeforeValidator(_backend), TEXT]
RangeBins = Annotated[Union[RangeBinMode, int], BeforeValidator(_range_bins),
                      _leaf("a string or an integer", _int_or_text)]
Section = _mapping("a mapping")


def _auto_or_int(lo, hi):
    """A BeforeValidator for ``'auto'`` or an integer in [lo, hi] (the spectrogram's window and FFT lengths)."""

    def check(v):
        if isinstance(v, int) and not isinstance(v, bool) and not (lo <= v <= hi):
            _fail(f"must be 'auto' or an integer in [{lo}, {hi}], got {v}")
        return v

    return BeforeValidator(check)


def _auto_or_integer(v):
    return v if v == "auto" or (isinstance(v, int) and not isinstance(v, bool)) else None


#: processing.spectrogram_length / spectrogram_nfft: 'auto' or an integer (nfft: or null, the window length)
StftLength = Annotated[Union[Literal["auto"], int], _auto_or_int(4, 65536),
                       _leaf("'auto' or an integer", _auto_or_integer)]
StftNfft = Optional[Annotated[Union[Literal["auto"], int], _auto_or_int(4, 1 << 20),
                              _leaf("'auto', an integer or null", _auto_or_integer)]]


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, validate_default=False)


class Sea(_Section):
    """The seaway: wave spectrum, heading, spreading, and the sea surface as a reflector."""

    sea_state: Annotated[IntegerOrNull, In(0, 9)] = Field(
        4, description="WMO sea state; sets Hs (and Tp for two-parameter spectra) from the sea-state table unless "
                       "hs_m is given")
    hs_m: NumberOrNull = Field(None, ge=0, le=30, description="significant wave height (instead of sea_state); at "
                                                              "most 30 m, above any recorded sea")
    spectrum: Annotated[SpectrumKind, TEXT] = Field(
        "ittc", description="wave spectrum: ittc (modified Pierson-Moskowitz, Hs only, paper eq. 1), bretschneider "
                            "or jonswap (Hs and Tp)")
    tp_s: NumberOrNull = Field(None, gt=0, le=40, description="peak period of a two-parameter spectrum (default: "
                                                              "the sea-state table)")
    gamma: Annotated[Number, In(1, 10)] = Field(3.3, description="JONSWAP peak enhancement factor")
    heading_deg: Annotated[Number, In(-360, 360)] = Field(
        45.0, description="encounter angle chi of the waves: 0 head seas, 90 beam seas from starboard, 180 "
                          "following seas (docs/conventions.md)")
    spreading: Annotated[SpreadingKind, TEXT] = Field("none", description="directional spreading: none "
                                                                       "(long-crested), cos2s or cos2")
    spreading_s: Number = Field(10.0, gt=0, le=1000, description="cos-2s spreading exponent s, dimensionless "
                                                                 "(swell ~ 75; 1000 is all but long-crested)")
    num_directions: Annotated[Integer, In(1, 181)] = Field(15, description="direction bins of a spread sea")
    reflect: Flag = Field(False, description="the sea surface reflects (multipath) in the image_method, sionna and "
                                             "po backends")
    permittivity: NumberOrNull = Field(None, gt=1, description="real relative permittivity of the sea (default: "
                                                               "ITU-R P.527 sea water from temperature_c and "
                                                               "salinity_psu)")
    conductivity_s_m: NumberOrNull = Field(None, ge=0, description="conductivity of the sea, with permittivity")
    temperature_c: Annotated[Number, In(-2, 40)] = Field(20.0, description="sea-water temperature for ITU-R P.527")
    salinity_psu: Annotated[Number, In(0, 40)] = Field(35.0, description="sea-water salinity for ITU-R P.527")
    roughness: Annotated[RoughnessKind, TEXT] = Field(
        "none", description="rough-sea factor on the coherent sea reflection of image_method and sionna (with "
                            "reflect: true): none (flat sea), ament, or miller_brown (with its Bessel term), from "
                            "the run's Hs")
    clutter: Annotated[ClutterKind, TEXT] = Field(
        "off", description="sea clutter added to the echoes: off, nrl (Gregers-Hansen & Mital 2012), git (Horst et "
                           "al. 1978) or hybrid (Reilly & Dockery 1990) mean reflectivity, compound-K statistics, "
                           "Doppler from the run's waves (docs/models.md)")
    clutter_shape: NumberOrNull = Field(
        None, gt=0, le=1000, description="K-distribution shape nu of the clutter of a compressed range cell (what "
                                         "the echoes show; default: the empirical model of Ward, Tough & Watts "
                                         "2006 from grazing angle and cell area)")
    clutter_texture_time_s: Number = Field(1.0, gt=0, le=1000, description="decorrelation time (1/e) of the "
                                                                           "clutter texture (Ward et al. 2006: of "
                                                                           "the order of a second)")
    clutter_texture_length_m: Number = Field(10.0, gt=0, le=100000, description="decorrelation length (1/e) of the "
                                                                                "clutter texture in range (Ward et "
                                                                                "al. 2006: metres to tens of "
                                                                                "metres)")
    clutter_velocity_spread_m_s: Number = Field(0.25, ge=0, le=10, description="rms radial velocity of the short, "
                                                                               "unresolved waves: the width of "
                                                                               "each Bragg line (Ward et al. 2006: "
                                                                               "speckle decorrelates in ~10 ms at X "
                                                                               "band)")

    @model_validator(mode="before")
    @classmethod
    def _height(cls, data):
        if isinstance(data, dict) and data.get("clutter") is False:  # YAML 1.1 reads a bare `off` as false
            data = {**data, "clutter": "off"}
        if isinstance(data, dict) and data.get("hs_m") is not None:
            if data.get("sea_state") is not None:
                _fail("give sea.sea_state or sea.hs_m, not both")
            data = {**data, "sea_state": None}
        return data


class Block(_Section):
    """A superstructure block of a parametric ship: a box of given centre and size (construction frame: x forward
    from midships, y to port, z above the baseline)."""

    name: TextOrNull = Field(None, description="name of the block (its points are labelled with it)")
    x_m: Number = Field(..., description="centre, forward of midships")
    y_m: Number = Field(0.0, description="centre, to port of the centre line")
    z_m: Number = Field(..., ge=0, description="bottom of the block above the baseline")
    length_m: Number = Field(..., gt=0, description="length (along x)")
    width_m: Number = Field(..., gt=0, description="width (along y)")
    height_m: Number = Field(..., gt=0, description="height")


class Mast(_Section):
    """The mast of a parametric ship: a vertical square post."""

    x_m: Number = Field(..., description="position, forward of midships")
    y_m: Number = Field(0.0, description="position, to port of the centre line")
    top_m: Number = Field(..., gt=0, description="top above the baseline")
    base_m: NumberOrNull = Field(None, ge=0, description="foot above the baseline (default: the deck)")
    section_m: Number = Field(0.3, gt=0, le=5, description="side of its square section")


class Parametric(_Section):
    """A ship from its particulars (``ship.hull: parametric``): a hard-chined hull, flat-bottomed or vee, vertical
    sides, raked or square ends whose rakes are solved for the block coefficient, superstructure blocks and a
    mast (docs/ship-model.md)."""

    name: TextOrNull = Field(None, description="name of the ship")
    length_m: Number = Field(..., gt=1, le=500, description="length between perpendiculars")
    beam_m: Number = Field(..., gt=0.5, le=100, description="beam")
    draught_m: Number = Field(..., gt=0.05, le=30, description="design draught, even keel")
    depth_m: Number = Field(..., gt=0.1, le=60, description="depth, baseline to the deck at the side")
    block_coefficient: Annotated[NumberOrNull, In(0.3, 1.0)] = Field(
        None, description="block coefficient C_B at the design draught (default: rakes of 30 % of the length)")
    section: Annotated[SectionForm, TEXT] = Field("box", description="midship section: box (flat bottom, vertical "
                                                                     "sides) or vee (deadrise_deg)")
    deadrise_deg: Annotated[Number, In(0, 40)] = Field(12.0, description="deadrise of a vee section")
    bow: Annotated[BowForm, TEXT] = Field("raked", description="bow: raked (the bottom rises to the deck at the "
                                                               "bow) or square (a vertical stem)")
    stern: Annotated[SternForm, TEXT] = Field("transom", description="stern: transom (immersed by "
                                                                     "transom_immersion of the draught) or raked")
    transom_immersion: Annotated[Number, In(0, 1)] = Field(0.3, description="immersed fraction of the draught at "
                                                                            "the transom")
    kg_m: NumberOrNull = Field(None, gt=0, description="height of G above the baseline (default: 0.6 depth, an "
                                                       "estimate)")
    radii_m: Optional[Annotated[list[Number], LIST]] = Field(
        None, description="radii of gyration k_xx, k_yy, k_zz about G (default 0.40 B, 0.25 L, 0.25 L)")
    superstructure: Annotated[list[Block], LIST] = Field(default_factory=list,
                                                         description="superstructure blocks")
    mast: Optional[Mast] = Field(None, description="the mast")

    @field_validator("radii_m")
    @classmethod
    def _three(cls, v):
        if v is not None and (len(v) != 3 or any(r <= 0 for r in v)):
            _fail(f"must be three radii > 0 (k_xx, k_yy, k_zz), got {short_repr(v)}")
        return v

    @model_validator(mode="after")
    def _sizes(self):
        if self.draught_m >= self.depth_m:
            _fail(f"ship.parametric.draught_m: must be below depth_m ({self.depth_m:g}), got {self.draught_m:g}")
        return self


#: named hulls of ship.hull (anything else is a mesh file)
HULL_NAMES = ("lcu1610", "box", "wigley", "s175", "parametric")
#: particulars a named hull is rebuilt with (the others refuse them)
_REBUILT = {"box": ("length_m", "beam_m", "draught_m"), "wigley": ("length_m", "beam_m", "draught_m")}


class Ship(_Section):
    """The ship: its hull (the one source of the mesh, the points, the hydrostatics and the RAOs), loading, RAOs
    and scatterers."""

    hull: Text = Field("lcu1610", description="the ship: lcu1610 (the LCU 1610 as built), box (the earlier box test "
                                              "hull), wigley, s175 (from its offsets in ../shared/data/s175), "
                                              "parametric (ship.parametric), or a PLY/OBJ hull mesh (body frame, "
                                              "metres, waterline z = 0; relative to the scenario file)")
    loading: Annotated[Loading, TEXT] = Field("full", description="loading of the lcu1610: full (381 t) or light "
                                                                  "(203 t)")
    parametric: Optional[Parametric] = Field(None, description="the particulars of ship.hull: parametric")
    model: Annotated[ShipModel, TEXT] = Field("lcu1610", description="kept for old scenarios (the ship is "
                                                                  "ship.hull)")
    speed_kn: Annotated[Number, In(0, 60)] = Field(5.0, description="ship speed through the water")
    length_m: NumberOrNull = Field(None, gt=0, description="length of the box or wigley hull (rebuilt with it; the "
                                                           "other hulls refuse it)")
    beam_m: NumberOrNull = Field(None, gt=0, description="beam of the box or wigley hull (rebuilt with it)")
    draught_m: NumberOrNull = Field(None, gt=0, description="draught of the box or wigley hull (rebuilt with it)")
    block_coefficient: Annotated[NumberOrNull, In(0.2, 1.0)] = Field(None, description="refused: the block "
                                                                                      "coefficient comes from the "
                                                                                      "hull (ship.parametric for "
                                                                                      "a ship of your own)")
    gm_m: NumberOrNull = Field(None, gt=0, description="transverse metacentric height GM: moves the hull's centre "
                                                       "of gravity to give it (every model: BEM, closed form, "
                                                       "shipsim ship); default: GM from the hull's weight estimate "
                                                       "and hydrostatics")
    roll_period_s: NumberOrNull = Field(None, gt=0, description="natural roll period of the closed-form RAOs "
                                                                "(default: the IMO Intact Stability Code estimate "
                                                                "from B, T, L and GM)")
    roll_damping: Annotated[NumberOrNull, In(1e-4, 1.99)] = Field(None, description="roll damping ratio zeta")
    rao: Annotated[RaoSource, TEXT] = Field(
        "bem", description="RAO source: bem (BEM of the hull by Capytaine; the tables of the lcu1610 at full load "
                           "and of the box are shipped, another hull or loading is solved once and cached, and "
                           "needs the bem extra), closed_form (from the hull's particulars), or table "
                           "(ship.rao_table; implied by it)")
    rao_table: TextOrNull = Field(None, description="RAO table CSV (format: docs/inputs.md) used with ship.rao: table "
                                                    "(implied when only rao_table is given); relative to the "
                                                    "scenario file")
    scatterers: Text = Field("hull", description="scatterer set: hull (derived from the hull's plates, edges and "
                                                 "corners; lcu1610 is the old name of the same), or a YAML/CSV "
                                                 "point file (x_m, y_m, z_m, rcs_m2; docs/inputs.md) or a PLY/OBJ "
                                                 "mesh to sample (relative to the scenario file)")
    num_points: Annotated[Integer, In(1, 100000)] = Field(100, description="points sampled from a mesh given as "
                                                                           "ship.scatterers")
    hull_mesh: TextOrNull = Field(None, description="a hull mesh file (as ship.hull: <file>; kept for old "
                                                    "scenarios)")

    @model_validator(mode="before")
    @classmethod
    def _rao_source(cls, data):
        if isinstance(data, dict) and data.get("rao_table") is not None and data.get("rao") is None:
            data = {**data, "rao": "table"}
        return data

    @property
    def hull_kind(self):
        """The hull's name, or 'mesh' for a mesh file (ship.hull or ship.hull_mesh)."""
        if self.hull_mesh is not None:
            return "mesh"
        return self.hull if self.hull in HULL_NAMES else "mesh"

    @property
    def hull_file(self):
        """The hull mesh file (ship.hull_mesh, or ship.hull when it is a file), or None."""
        if self.hull_mesh is not None:
            return self.hull_mesh
        return None if self.hull in HULL_NAMES else self.hull

    @model_validator(mode="after")
    def _rao_inputs(self):
        if self.rao == "table" and self.rao_table is None:
            _fail("ship.rao: 'table' needs ship.rao_table (a CSV file)")
        if self.rao != "table" and self.rao_table is not None:
            _fail(f"ship.rao_table: given with ship.rao = {self.rao!r}; give ship.rao: table, or drop rao_table")
        if self.hull_mesh is not None and self.hull != "lcu1610":
            _fail(f"ship.hull_mesh: given with ship.hull = {self.hull!r}; give the mesh file as ship.hull")
        kind = self.hull_kind
        if kind == "parametric" and self.parametric is None:
            _fail("ship.hull: 'parametric' needs the ship.parametric section (length_m, beam_m, draught_m, "
                  "depth_m, ...)")
        if kind != "parametric" and self.parametric is not None:
            _fail(f"ship.parametric: given with ship.hull = {self.hull!r}; set ship.hull: parametric")
        if self.loading != "full" and kind != "lcu1610":
            _fail(f"ship.loading: {self.loading!r} applies to the lcu1610 hull, got ship.hull = {self.hull!r}")
        for key in ("length_m", "beam_m", "draught_m", "block_coefficient"):
            if getattr(self, key) is None or key in _REBUILT.get(kind, ()):
                continue
            where = {"lcu1610": "the LCU 1610 is built as designed (docs/ship-model.md)",
                     "s175": "the S-175 is built from its offsets", "mesh": "the hull is the mesh file",
                     "parametric": "give it in ship.parametric", "box": "the box has C_B = 1",
                     "wigley": "the Wigley hull has C_B = 4/9"}[kind]
            _fail(f"ship.{key}: refused for ship.hull = {self.hull if kind != 'mesh' else 'a mesh file'!r}: "
                  f"{where}; describe another ship with ship.hull: parametric (length_m, beam_m, draught_m, "
                  "block_coefficient in ship.parametric), so that its mesh, points, hydrostatics and RAOs agree")
        if self.rao == "bem" and self.roll_period_s is not None:
            _fail("ship.roll_period_s: applies to the closed-form RAOs, but ship.rao is 'bem', whose roll period "
                  "comes from the hull's inertia and added inertia; give ship.gm_m, or ship.rao: closed_form")
        if self.scatterers == "lcu1610" and kind != "lcu1610":
            _fail(f"ship.scatterers: 'lcu1610' is the LCU's own point set, but ship.hull is {self.hull!r}; use "
                  "ship.scatterers: hull (the points of this hull)")
        return self


class Motion(_Section):
    """The motion synthesis."""

    dofs: Annotated[list[Dof], LIST] = Field(["heave", "roll", "pitch", "yaw"],
                                             description="degrees of freedom of the default case")
    num_frequencies: Annotated[Integer, In(1, 20000)] = Field(200, description="wave components per direction")


class Geometry(_Section):
    """Where the ship is and where it goes, seen from the radar (docs/conventions.md has a picture)."""

    range_m: Number = Field(5000.0, gt=0, description="ground range from the radar to the ship's reference point "
                                                      "at t = 0, along earth +x (the line of sight)")
    course_deg: Annotated[Number, In(-360, 360)] = Field(
        45.0, description="ship course counter-clockwise from the line of sight radar -> ship: 0 sails straight "
                          "away from the radar (stern-on), 180 straight towards it (bow-on); the radar aspect "
                          "angle (0 = bow-on) is 180 - course_deg")
    aspect_deg: Annotated[NumberOrNull, In(-360, 360)] = Field(
        None, description="deprecated name of course_deg (same value and meaning; a warning): read into "
                          "course_deg, so always null once validated")
    earth: Annotated[EarthModel, TEXT] = Field("flat", description="earth of the clutter geometry (grazing "
                                                                   "angles): flat, or 4/3 (effective radius of "
                                                                   "standard refraction)")

    @model_validator(mode="after")
    def _renamed(self):
        if self.aspect_deg is not None:  # the deprecated name: its value becomes course_deg
            if "course_deg" in self.model_fields_set:
                _fail("give geometry.course_deg (aspect_deg is its deprecated name), not both")
            _deprecated("geometry.aspect_deg")
            object.__setattr__(self, "course_deg", self.aspect_deg)
            object.__setattr__(self, "aspect_deg", None)
            self.__pydantic_fields_set__.discard("aspect_deg")
            self.__pydantic_fields_set__.add("course_deg")
        return self


class Radar(_Section):
    """The radar: position, waveform, link budget."""

    height_m: Number = Field(20.0, ge=0, description="antenna height above the mean sea surface")
    carrier_hz: Number = Field(3.0e9, gt=0, description="carrier frequency")
    bandwidth_hz: Number = Field(100.0e6, gt=0, description="LFM sweep bandwidth")
    prf_hz: Number = Field(500.0, gt=0, description="pulse repetition frequency")
    pulse_width_s: Number = Field(10.0e-6, gt=0, description="pulse length")
    sampling_rate_hz: Number = Field(120.0e6, gt=0, description="complex baseband sampling rate (>= bandwidth_hz)")
    pulse_edge_fraction: Annotated[Number, In(0, 0.5)] = Field(0.05, description="raised-cosine edge of the pulse "
                                                                                 "envelope (fraction of the pulse)")
    range_window_m: NumberOrNull = Field(None, gt=0, description="receive-window length (default: the ship's "
                                                                 "extent plus margins around its track)")
    range_gate: Annotated[RangeGate, TEXT] = Field(
        "auto", description="receive window: fixed (one window over the whole track), track (a gate on the ship's "
                            "mean track, moved in whole bins every block of 1000 pulses, so a long record needs "
                            "few bins), auto (track when it needs under half the bins of fixed)")
    window: Annotated[PulseWindow, TEXT] = Field("hann", description="range-compression taper")
    sidelobe_floor_db: Annotated[Number, In(-140, -20)] = Field(-70.0, description="compressed-response table "
                                                                                   "truncation")
    peak_power_w: Number = Field(1000.0, gt=0, description="transmitted peak power")
    antenna_gain_db: Annotated[Number, In(-30, 80)] = Field(30.0, description="antenna gain (transmit = receive)")
    losses_db: Annotated[Number, In(0, 100)] = Field(3.0, description="system losses")
    noise_figure_db: Annotated[Number, In(0, 40)] = Field(3.0, description="receiver noise figure")
    temperature_k: Number = Field(290.0, gt=0, description="reference noise temperature")
    noise: Flag = Field(True, description="add thermal noise")
    polarization: Annotated[Polarization, TEXT] = Field("V", description="transmit and receive polarisation (sea "
                                                                         "reflection and clutter)")
    azimuth_beamwidth_deg: Number = Field(2.0, gt=0, le=360, description="one-way 3 dB azimuth beamwidth "
                                                                         "(Gaussian beam; the clutter cells)")
    elevation_beamwidth_deg: Number = Field(10.0, gt=0, le=180, description="one-way 3 dB elevation beamwidth "
                                                                            "(Gaussian beam pointed at the ship at "
                                                                            "t = 0; the clutter cells)")


class Processing(_Section):
    """Slow-time processing: motion compensation, spectrogram, range-Doppler."""

    motion_compensation: Flag = Field(True, description="remove the bulk phase history of the ship's mean track")
    spectrogram_window: Annotated[StftWindow, TEXT] = Field("hann", description="STFT window")
    spectrogram_length: StftLength = Field(
        "auto", description="STFT window length [pulses]: auto (from the expected micro-Doppler's rms spread and "
                            "chirp rate, docs/models.md 'Spectrogram window'; the run reports it) or an integer")
    spectrogram_hop: Annotated[Integer, In(1, 65536)] = Field(8, description="STFT hop [pulses]")
    spectrogram_nfft: StftNfft = Field(
        "auto", description="FFT length of the STFT (>= spectrogram_length): auto (the next power of two >= twice "
                            "the window; >= the window where that passes the spectrogram-cell limit), an "
                            "integer, or null (the window length)")
    range_bins: RangeBins = Field("sum", description="slow-time signal: sum (coherent sum over bins), incoherent "
                                                     "(sum of per-bin spectrograms) or a bin index")
    cpi_pulses: Annotated[Integer, In(2, 1 << 20)] = Field(256, description="pulses of the range-Doppler map's "
                                                                            "coherent interval")


class Outputs(_Section):
    """What a run writes."""

    raw_iq: Flag = Field(False, description="synthesise and keep raw fast-time IQ (FFT matched filter)")
    figures: Flag = Field(True, description="draw the figures (docs/results.md)")
    figure_format: Annotated[FigureFormat, TEXT] = Field(
        "png", description="file format of the figures: png (raster at figure_dpi), pdf or svg (vector; their "
                           "images at figure_dpi); shipsim plot --format redraws in another")
    figure_dpi: Annotated[Integer, In(50, 1200)] = Field(150, description="resolution of the figures [dots per "
                                                                         "inch] (shipsim plot --dpi)")
    range_doppler: Flag = Field(True, description="compute the range-Doppler map")


class Isar(_Section):
    """ISAR images of the ship (docs/isar.md): off unless enabled; the bandwidth is the radar's
    (radar.bandwidth_hz: c / (2 B) range resolution)."""

    enabled: Flag = Field(False, description="compute ISAR images of every case (off: no ISAR work)")
    selection: Annotated[IsarSelection, TEXT] = Field(
        "max_contrast", description="imaging window: max_contrast (the window of highest image contrast times Doppler "
                                    "spread, position and length between min_window_s and max_window_s, among "
                                    "those whose Doppler spread reaches the record's median), motion (the window_s "
                                    "where the effective rotation is largest and steady), fixed (start_s, window_s), "
                                    "sequence (windows of window_s every hop_s over the record)")
    window_s: Number = Field(1.0, gt=0, description="imaging window length (motion, fixed, sequence)")
    min_window_s: Number = Field(0.5, gt=0, description="shortest window of the max_contrast search")
    max_window_s: Number = Field(2.0, gt=0, description="longest window of the max_contrast search")
    start_s: NumberOrNull = Field(None, ge=0, description="start of the fixed window (default: centred in the "
                                                          "record)")
    hop_s: NumberOrNull = Field(None, gt=0, description="hop between the sequence's windows (default window_s)")
    min_spread: Number = Field(1.0, ge=0, description="max_contrast: a window competes only if its Doppler spread "
                               "is at least this times the record's median (1: the half of the record showing the "
                               "most rotation; 0: any window)")
    weight_spread: Flag = Field(True, description="max_contrast: score a window by its contrast times its Doppler "
                                "spread over the median (false: contrast alone, which prefers a stalled rotation)")
    max_variation: Number = Field(0.25, gt=0, description="motion rule: largest std / mean of the effective "
                                                          "rotation rate over the window")
    range_alignment: Annotated[IsarAlignment, TEXT] = Field(
        "correlation", description="range alignment after the mean-track gate: correlation (envelope "
                                   "correlation), entropy (minimum entropy of the mean profile), ideal (the "
                                   "truth), none")
    autofocus: Annotated[IsarAutofocus, TEXT] = Field(
        "pga", description="phase autofocus: dominant (dominant scatterer), pga (phase gradient), min_entropy, "
                           "ideal (the truth), none")
    formation: Annotated[IsarFormation, TEXT] = Field(
        "range_doppler", description="range_doppler (FFT over the window), stft or spwvd (range-instantaneous-"
                                     "Doppler at the window centre over rid_window_s)")
    window: Annotated[IsarWindow, TEXT] = Field("hann", description="slow-time taper of the image")
    rid_window_s: Number = Field(0.25, gt=0, description="stft / spwvd: time-frequency window length")
    doppler_bins: Annotated[IntegerOrNull, In(4, 1 << 16)] = Field(None, description="Doppler bins of an image "
                                                                                     "(default 2x the window's "
                                                                                     "pulses, at most 4096)")
    range_cells: Annotated[IntegerOrNull, In(8, 1 << 14)] = Field(None, description="range cells of an image "
                                                                                    "about the mean track "
                                                                                    "(default: the ship's extent "
                                                                                    "plus 10 m each side)")
    max_windows: Annotated[Integer, In(1, 1000)] = Field(50, description="most images of a sequence")


class Sionna(_Section):
    """Options of the Sionna RT backend."""

    retrace: Annotated[RetraceMode, TEXT] = Field("adaptive", description="when to trace: every pulse, fixed "
                                                                          "interval, or adaptive")
    retrace_every: Annotated[Integer, In(1, 100000)] = Field(10, description="pulses between traces (retrace: "
                                                                             "fixed)")
    retrace_angle_deg: Number = Field(1.0, gt=0, description="adaptive: trace again after the pose turned this "
                                                             "much")
    retrace_translation_m: Number = Field(2.0, gt=0, description="adaptive: trace again after the pose moved this "
                                                                 "much")
    retrace_max_pulses: Annotated[Integer, In(1, 1000000)] = Field(100, description="adaptive: longest interval "
                                                                                    "between traces")
    retrace_box_margin_m: Number = Field(0.5, ge=0, description="adaptive: widening of the target box for the "
                                                                "visibility classes")
    length_mode: Annotated[LengthMode, TEXT] = Field("float64", description="path lengths: float64 from the traced "
                                                                            "virtual sources, or Sionna's own "
                                                                            "float32 delays")
    samples_per_sp: Annotated[Integer, In(1, 10000000)] = Field(256, description="rays per scattering point")
    sea_paths: Annotated[SeaPathMode, TEXT] = Field(
        "analytic", description="flat-sea bounce paths: analytic (the specular point of the plane z = 0 for every "
                                "point, legs tested by ray casts against the scene's other shapes: deterministic) "
                                "or traced (Sionna's sampled search, which misses some paths of points near the "
                                "water)")


class Po(_Section):
    """Options of the physical-optics backend (backend: po): the hull mesh's facets, shadowing, sea paths."""

    max_facet_m: NumberOrNull = Field(None, gt=0, description="longest facet edge after subdivision (default: half "
                                                              "the range resolution, c / (4 radar.bandwidth_hz), "
                                                              "with facet_response centroid; max(0.75 m, that) with "
                                                              "range_strips)")
    facet_response: Annotated[PoFacetResponse, TEXT] = Field(
        "auto", description="a facet's response across the band: centroid (one path at its centroid's delay, facets "
                            "subdivided to c / (4B)), range_strips (paths at the facet's iso-range cuts with hat "
                            "weights, docs/models.md section 8) or auto (range_strips where the centroid rule would "
                            "make more than 50 000 facets: above about 110 MHz for the default hull)")
    strip_cells: Annotated[Number, In(0.01, 1.0)] = Field(0.25, description="widest range strip with facet_response "
                                                                          "range_strips, in range cells c / (2B)")
    recast_deg: Number = Field(0.01, ge=0, description="re-cast the shadowing rays when the body-frame direction to "
                                                       "the radar (or its sea image) has turned this much since the "
                                                       "last cast; 0: every pulse")
    recast_max_pulses: Annotated[Integer, In(1, 1000000)] = Field(500, description="longest interval between "
                                                                                   "casts")
    sea_paths: Flag = Field(True, description="the three hull-sea paths per facet when sea.reflect is true (false: "
                                              "direct paths only)")
    material: Annotated[PoMaterial, TEXT] = Field(
        "pec", description="hull surface: pec (perfect conductor) or fresnel (the PEC amplitude times the Fresnel "
                           "reflection of permittivity / conductivity_s_m at the local incidence)")
    permittivity: Number = Field(4.0, gt=1, description="real relative permittivity of a fresnel hull")
    conductivity_s_m: Number = Field(0.0, ge=0, description="conductivity of a fresnel hull")
    ray_offset_m: Number = Field(1.0e-3, gt=0, le=1, description="start of a shadowing ray off its facet, along the "
                                                                 "normal")
    device: Annotated[PoDevice, TEXT] = Field(
        "cpu", description="where the shadow rays are traced: cpu (Mitsuba's LLVM variant), cuda (its CUDA variant: "
                           "refused before the first pulse where Dr.Jit finds no CUDA device) or auto (cuda where "
                           "there is one, else cpu)")


def _case_name(v):
    if not isinstance(v, str) or not v:
        _fail(f"must be a non-empty string, got {short_repr(v)}")
    return v


class Case(BaseModel):
    """One case: a name and the DOFs it enables (same sea and seed as the other cases)."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    name: Annotated[str, BeforeValidator(_case_name)] = Field(description="case name (figures, result coordinate)")
    dofs: Optional[Annotated[list[Dof], LIST]] = Field(None, description="enabled DOFs (default: motion.dofs)")


def _cases(v):
    if v is None:
        return None
    if not isinstance(v, list):
        _fail(f"must be a list of cases, got {short_repr(v)}")
    if not v:
        _fail("must list at least one case (or leave cases out for one case 'all' with motion.dofs), got []")
    for i, c in enumerate(v):
        if not isinstance(c, (dict, Case)):
            _fail(f"must be a mapping with name and dofs, got {short_repr(c)}", i)
    return v


def _result_name(v):
    if v is not None and not NAME_RE.match(v):
        _fail(f"must be a plain file name (a letter or digit, then letters, digits, '.', '_' or '-'; at most "
              f"128 characters), got {short_repr(v)}")
    return v


SECTIONS = {"sea": Sea, "ship": Ship, "motion": Motion, "geometry": Geometry, "radar": Radar,
            "processing": Processing, "outputs": Outputs, "sionna": Sionna, "po": Po, "isar": Isar}


class Scenario(_Section):
    """A whole scenario. Sections as attributes (``cfg.radar.prf_hz``); :attr:`cases` always filled in."""

    name: Annotated[TextOrNull, AfterValidator(_result_name)] = Field(
        None, description="result name, a plain file name (letters, digits, . _ -; at most 128 characters); "
                          "default: the scenario file's name")
    description: Text = Field("", description="free text stored with the result")
    seed: Annotated[Integer, In(0, MAX_SEED)] = Field(0, description="seed of every random stream of the run")
    duration_s: Number = Field(10.0, gt=0, description="record length (pulses = duration_s * prf_hz)")
    backend: Backend = Field("free_space", description="propagation backend (shipsim.backends.registry: the "
                                                       "built-ins, registered classes and installed plug-ins)")
    backend_options: Annotated[dict[str, Any], BeforeValidator(_options)] = Field(
        default_factory=dict, description="options of a plug-in backend, a mapping of option names to values: "
                                          "checked by the build stage against that backend's own pydantic "
                                          "options_model, not here")
    scene: TextOrNull = Field(None, description="Mitsuba XML scene of the sionna backend (default: the packaged "
                                                "landing-craft scene); relative to the scenario file")
    sea: Annotated[Sea, Section] = Field(default_factory=Sea, description=Sea.__doc__)
    ship: Annotated[Ship, Section] = Field(default_factory=Ship, description=Ship.__doc__)
    motion: Annotated[Motion, Section] = Field(default_factory=Motion, description=Motion.__doc__)
    geometry: Annotated[Geometry, Section] = Field(default_factory=Geometry, description=Geometry.__doc__)
    radar: Annotated[Radar, Section] = Field(default_factory=Radar, description=Radar.__doc__)
    processing: Annotated[Processing, Section] = Field(default_factory=Processing, description=Processing.__doc__)
    outputs: Annotated[Outputs, Section] = Field(default_factory=Outputs, description=Outputs.__doc__)
    sionna: Annotated[Sionna, Section] = Field(default_factory=Sionna, description=Sionna.__doc__)
    po: Annotated[Po, Section] = Field(default_factory=Po, description=Po.__doc__)
    isar: Annotated[Isar, Section] = Field(default_factory=Isar, description=Isar.__doc__)
    cases: Annotated[Optional[list[Case]], BeforeValidator(_cases)] = Field(
        None, description="cases of the run (default: one case 'all' with motion.dofs)")

    @model_validator(mode="after")
    def _cross(self):
        s, p, pr = self.sea, self.radar, self.processing
        if s.spectrum == "ittc" and s.tp_s is not None:
            _fail(f"sea.tp_s: the one-parameter ITTC spectrum takes Hs only, got tp_s = {s.tp_s!r}; use spectrum: "
                  "bretschneider or jonswap to give a period")
        if s.conductivity_s_m is not None and s.permittivity is None:
            _fail(f"sea.conductivity_s_m: given ({s.conductivity_s_m!r}) without sea.permittivity; give both, or "
                  "neither to use ITU-R P.527 sea water")
        if s.roughness != "none" and not s.reflect:
            _fail(f"sea.roughness: given ({s.roughness!r}) without sea.reflect: true; it scales the sea reflection, "
                  "so set sea.reflect: true, or leave sea.roughness out")
        if s.spectrum != "ittc" and s.tp_s is None and (s.sea_state is None or s.hs_m is not None):
            _fail(f"sea.tp_s: spectrum {s.spectrum!r} needs a peak period, got None")
        # with spectrogram_length: auto these are checked by the build stage, which chooses the window
        if pr.spectrogram_length != "auto" and pr.spectrogram_hop > pr.spectrogram_length:
            _fail(f"processing.spectrogram_hop: must be <= spectrogram_length ({pr.spectrogram_length}), got "
                  f"{pr.spectrogram_hop}")
        if (pr.spectrogram_length != "auto" and isinstance(pr.spectrogram_nfft, int)
                and pr.spectrogram_nfft < pr.spectrogram_length):
            _fail(f"processing.spectrogram_nfft: must be >= spectrogram_length ({pr.spectrogram_length}), got "
                  f"{pr.spectrogram_nfft}")
        names = set()
        for i, c in enumerate(self.cases or []):
            if c.name in names:
                _fail(f"cases[{i}].name: duplicate case name {c.name!r}")
            names.add(c.name)
        if p.sampling_rate_hz < p.bandwidth_hz:
            _fail(f"radar.sampling_rate_hz: must be >= radar.bandwidth_hz ({p.bandwidth_hz:g}), got "
                  f"{p.sampling_rate_hz:g}")
        if p.carrier_hz <= p.bandwidth_hz / 2:
            _fail(f"radar.carrier_hz: must be above half the LFM bandwidth ({p.bandwidth_hz / 2:g} Hz) so the "
                  f"sweep stays at positive frequencies, got {p.carrier_hz:g}")
        npul = self.duration_s * p.prf_hz
        if not math.isfinite(npul) or npul > MAX_PULSES + 0.5:
            shown = f"{npul:.3g}" if not math.isfinite(npul) or npul > 1e15 else f"{int(round(npul))}"
            _fail(f"duration_s: gives {shown} pulses, above the limit {MAX_PULSES} (duration_s * prf_hz)")
        if int(round(npul)) < 1:
            _fail(f"duration_s: gives {int(round(npul))} pulses at radar.prf_hz = {p.prf_hz:g}; need >= 1")
        return self

    # -- derived values -------------------------------------------------------------------------------------
    @property
    def num_pulses(self):
        """Pulses of the run: round(duration_s * prf_hz)."""
        return int(round(self.duration_s * self.radar.prf_hz))

    @property
    def course_deg(self):
        """The ship course [deg] (geometry.course_deg; a deprecated geometry.aspect_deg is read into it)."""
        return self.geometry.course_deg

    @property
    def run_cases(self):
        """The cases with their DOFs filled in: list of (name, tuple of DOFs in DOFS order)."""
        cs = self.cases or [Case(name="all", dofs=list(self.motion.dofs))]
        return [(c.name, tuple(d for d in DOFS if d in (c.dofs if c.dofs is not None else self.motion.dofs)))
                for c in cs]

    def to_dict(self):
        """Plain nested dict of every key (defaults filled in; cases resolved)."""
        d = self.model_dump(mode="python")
        d["cases"] = [{"name": n, "dofs": list(ds)} for n, ds in self.run_cases]
        return d

    def override(self, changes=None, **kw):
        """A re-validated copy with keys changed: ``changes`` maps dotted paths (``"sea.heading_deg"``) or
        section names (a mapping merged into that section) to values. Raises :class:`ConfigError`."""
        d = self.model_dump(mode="python", exclude_unset=True)  # the user's choices, so cross-key rules see them
        items = dict(changes or {})
        items.update(kw)
        for path, value in items.items():
            keys = path.split(".")
            tgt = d
            for k in keys[:-1]:
                if not isinstance(tgt.get(k), dict):
                    tgt[k] = {}
                tgt = tgt[k]
            if isinstance(value, dict) and isinstance(tgt.get(keys[-1]), dict):
                tgt[keys[-1]] = {**tgt[keys[-1]], **value}
            else:
                tgt[keys[-1]] = value
            # a key set under either name replaces the other (geometry.course_deg and its deprecated aspect_deg)
            leaves = {f"{path}.{k}" for k in value} if isinstance(value, dict) else {path}
            for leaf in leaves:
                other = _RENAMED.get(leaf)
                if other is not None and other not in leaves:
                    sect, key = other.rsplit(".", 1)
                    if isinstance(d.get(sect), dict):
                        d[sect].pop(key, None)
        return validate(d, source=self.source)

    @property
    def source(self):
        """The scenario file this came from (or None)."""
        return getattr(self, "_source", None)


def key_path(loc):
    """The key path of a pydantic error location: ``sea.heading_deg``, ``cases[2].dofs`` (the one-line messages'
    names; also the sweep file's, :func:`shipsim.sweep.spec.format_error`)."""
    s = ""
    for part in loc:
        if isinstance(part, int):
            s += f"[{part}]"
        else:
            s += f".{part}" if s else str(part)
    return s


def _core(tp):
    """``tp`` without its Annotated and Optional wrappers."""
    while True:
        origin = typing.get_origin(tp)
        if origin is Annotated:
            tp = typing.get_args(tp)[0]
        elif origin is Union and type(None) in typing.get_args(tp) and len(typing.get_args(tp)) == 2:
            tp = next(a for a in typing.get_args(tp) if a is not type(None))
        else:
            return tp


def field_at(model, loc):
    """(FieldInfo or None, type) of the key at ``loc`` below ``model`` (list items and mapping values followed);
    (None, None) when ``loc`` leaves the models."""
    field, tp = None, model
    for part in loc:
        core = _core(tp)
        origin = typing.get_origin(core)
        if isinstance(part, int) and origin is list:
            field, tp = None, typing.get_args(core)[0]
        elif origin is dict:
            field, tp = None, typing.get_args(core)[1]
        elif isinstance(core, type) and issubclass(core, BaseModel) and part in core.model_fields:
            field = core.model_fields[part]
            tp = field.annotation
        else:
            return None, None
    return field, tp


def _known(model, loc):
    """The keys of the mapping that holds ``loc`` (sorted, unless its model sets ``KNOWN_IN_ORDER``)."""
    core = _core(field_at(model, loc[:-1])[1])
    if not (isinstance(core, type) and issubclass(core, BaseModel)):
        return []
    names = list(core.model_fields)
    return names if getattr(core, "KNOWN_IN_ORDER", False) else sorted(names)


def _choices_of(tp):
    """The allowed values of a Literal type (inside Annotated/Optional/Union), or None."""
    if typing.get_origin(tp) is Literal:
        return list(typing.get_args(tp))
    if typing.get_origin(tp) in (Annotated, Union):
        for a in typing.get_args(tp):
            c = _choices_of(a)
            if c is not None:
                return c
    return None


def field_metadata(field, tp):
    """Every metadata object of a field: its own and those of the Annotated types it is made of."""
    out = list(field.metadata) if field is not None else []
    while tp is not None:
        origin = typing.get_origin(tp)
        if origin is Annotated:
            out += list(tp.__metadata__)
            tp = typing.get_args(tp)[0]
        elif origin is Union and type(None) in typing.get_args(tp) and len(typing.get_args(tp)) == 2:
            tp = next(a for a in typing.get_args(tp) if a is not type(None))
        else:
            tp = None
    return out


def _bound_text(typ, meta, ctx):
    """``must be > 0`` / ``must be in [0, 9]`` from the field's own constraint objects (their values as written)."""
    for m in meta:
        if isinstance(m, annotated_types.Interval) and m.ge is not None and m.le is not None and \
                typ in ("greater_than_equal", "less_than_equal"):
            return f"must be in [{m.ge}, {m.le}]"
    kinds = {"greater_than": (annotated_types.Gt, "gt", ">"), "greater_than_equal": (annotated_types.Ge, "ge", ">="),
             "less_than": (annotated_types.Lt, "lt", "<"), "less_than_equal": (annotated_types.Le, "le", "<=")}
    cls, attr, op = kinds[typ]
    for m in meta:
        if isinstance(m, (cls, annotated_types.Interval)) and getattr(m, attr, None) is not None:
            return f"must be {op} {getattr(m, attr)}"
    return f"must be {op} {ctx.get(attr)}"


def format_error(err: ValidationError, model=None):
    """One line from a pydantic ValidationError of ``model`` (default :class:`Scenario`): the first error, as
    ``key.path: message`` (``radar.prf_hz: must be > 0, got -5``)."""
    model = Scenario if model is None else model
    e = err.errors(include_url=False)[0]
    loc = tuple(e["loc"])
    typ = e["type"]
    ctx = e.get("ctx") or {}
    got = short_repr(e.get("input"))
    if typ == "shipsim":
        loc = loc + tuple(ctx.get("at") or ())
        msg = ctx["msg"]
        path = key_path(loc)
        if not loc or msg.startswith(path + "."):  # a cross-field rule: the message names its keys
            return msg
    elif typ == "extra_forbidden":
        msg = f"unknown key (known: {', '.join(_known(model, loc))})"
    elif typ in ("model_type", "model_attributes_type", "dict_type"):
        msg = f"must be a mapping, got {got}"
    elif typ == "missing":
        msg = "required key is missing"
    elif typ in ("greater_than", "greater_than_equal", "less_than", "less_than_equal"):
        value = e.get("input")
        if isinstance(value, str):  # a YAML 1.1 number string: shown as the number it was read as
            try:
                value = float(value)
            except ValueError:
                pass
        msg = f"{_bound_text(typ, field_metadata(*field_at(model, loc)), ctx)}, got {short_repr(value)}"
    elif typ == "literal_error" and _choices_of(field_at(model, loc)[1]) is not None:
        msg = f"must be one of {_choices_of(field_at(model, loc)[1])}, got {got}"
    else:
        msg = f"{e['msg']}, got {got}"
    path = key_path(loc)
    return f"{path}: {msg}" if path else msg


def validate(user, source=None):
    """Validate a user mapping (as read from YAML) into a :class:`Scenario`. Raises :class:`ConfigError`."""
    if user is None:
        user = {}
    if not isinstance(user, dict):
        raise ConfigError(f"scenario: must be a mapping, got {short_repr(user)}")
    try:
        cfg = Scenario.model_validate(user)
    except ValidationError as e:
        raise ConfigError(format_error(e)) from None
    if source is not None:
        object.__setattr__(cfg, "_source", str(source))
    return cfg


#: compatibility name: validate a mapping and fill in every default
resolve = validate


def defaults():
    """The default scenario as a plain nested dict."""
    return Scenario().to_dict()


def load(path):
    """Read and validate a scenario YAML file (:func:`shipsim.yamlio.read_yaml`: duplicate keys, alias bombs and
    non-UTF-8 files refused). Relative file paths inside it resolve against its folder; a scenario without
    ``name`` is named after the file."""
    from .yamlio import read_yaml

    path = Path(path)
    user = read_yaml(path, what="scenario file")
    if user is None:
        user = {}
    if not isinstance(user, dict):
        raise ConfigError(f"{path}: scenario must be a mapping, got {short_repr(user)}")
    base = path.resolve().parent
    user = copy.deepcopy(user)
    for sect, key in (("ship", "rao_table"), ("ship", "scatterers"), ("ship", "hull_mesh"), (None, "scene"),
                      ("ship", "hull")):
        holder = user if sect is None else user.get(sect)
        if isinstance(holder, dict):
            v = holder.get(key)
            if isinstance(v, str) and v and v not in ("lcu1610", "hull", *HULL_NAMES) and not Path(v).is_absolute():
                holder[key] = str((base / v).resolve())
    if user.get("name") is None:
        stem = re.sub(r"[^A-Za-z0-9._-]", "_", path.stem).lstrip("._-")[:128] or "scenario"
        user["name"] = stem
    try:
        return validate(user, source=path)
    except ConfigError as e:
        raise ConfigError(f"{path}: {e}") from None


def reference_markdown():
    """``docs/configuration.md``: every key with its type, unit, default, allowed values and meaning."""
    lines = ["# Configuration reference", "",
             "Generated from the typed models in `shipsim/config.py` by `shipsim config --reference` (a test "
             "checks that this file is up to date). Units are in the key names; SI inside the code.", "",
             "| key | type | unit | default | allowed | meaning |", "|---|---|---|---|---|---|"]

    from .backends import registry

    def leaf_type(field, tp):
        whats = [getattr(m.func, "what", None) for m in field_metadata(field, tp) if isinstance(m, BeforeValidator)]
        whats = [w for w in whats if w]
        if whats:
            return whats[-1]
        return "a mapping" if typing.get_origin(_core(tp)) is dict else "any"

    def allowed(name, field, tp):
        core = _core(tp)
        if name == "backend":
            return ", ".join(f"`{c}`" for c in registry.names(plugins=False)) + " or an installed plug-in"
        if name == "range_bins":
            return "`sum`, `incoherent` or a bin index >= 0"
        if name == "spectrogram_length":
            return "`auto` or [4, 65536]"
        if name == "spectrogram_nfft":
            return "`auto`, [4, 1048576] or null"
        if typing.get_origin(core) is list:
            return "subset of " + ", ".join(_choices_of(typing.get_args(core)[0]))
        if _choices_of(tp) is not None:
            return ", ".join(f"`{c}`" for c in _choices_of(tp))
        parts = []
        for m in field_metadata(field, tp):
            if isinstance(m, annotated_types.Interval):
                parts.append(f"[{m.ge}, {m.le}]")
            elif isinstance(m, annotated_types.Gt):
                parts.append(f"> {m.gt}")
            elif isinstance(m, annotated_types.Ge):
                parts.append(f">= {m.ge}")
            elif isinstance(m, annotated_types.Le):
                parts.append(f"<= {m.le}")
        if typing.get_origin(tp) is Union and type(None) in typing.get_args(tp):
            parts.append("or null")
        return " ".join(parts)

    def rows(model, prefix):
        for k, f in model.model_fields.items():
            core = _core(f.annotation)
            if k == "cases" or (isinstance(core, type) and issubclass(core, BaseModel)):
                continue
            d = f.get_default(call_default_factory=True)
            dtxt = "null" if d is None else (f"`{d}`" if not isinstance(d, bool) else str(d).lower())
            lines.append(f"| `{prefix}{k}` | {leaf_type(f, f.annotation)} | {unit_of(k)} | {dtxt} | "
                         f"{allowed(k, f, f.annotation)} | {f.description} |")

    rows(Scenario, "")
    for name, model in SECTIONS.items():
        lines += ["", f"## `{name}`: {model.__doc__.strip()}", "",
                  "| key | type | unit | default | allowed | meaning |", "|---|---|---|---|---|---|"]
        rows(model, f"{name}.")
    lines += ["", "## `cases`", "", "A list of `{name, dofs}` mappings: each case re-uses the run's sea, seed and "
              "radar with only its DOFs enabled (names unique; DOFs from " + ", ".join(DOFS) + "). Default: one "
              "case `all` with `motion.dofs`.", "", "## Cross-key rules", "",
              "* `sea.sea_state` or `sea.hs_m`, not both; `sea.tp_s` only with a two-parameter spectrum, which "
              "needs it unless the sea state gives one.",
              "* `sea.conductivity_s_m` only with `sea.permittivity`; `sea.roughness` only with `sea.reflect: true`.",
              "* `radar.sampling_rate_hz >= radar.bandwidth_hz`; `radar.carrier_hz > radar.bandwidth_hz / 2`.",
              "* `processing.spectrogram_hop <= spectrogram_length <= spectrogram_nfft`.",
              f"* `duration_s * radar.prf_hz` gives 1 to {MAX_PULSES} pulses.",
              *[f"* `{o}` is the deprecated name of `{n}`: one or the other, not both (a DeprecatedKeyWarning, once "
                "per process)." for o, n in DEPRECATED_KEYS.items()],
              "* What only the built run knows (the ship inside the radar's blind range, memory and work "
              "estimates, files that cannot be read) is checked by `shipsim validate` too, before any pulse: "
              "see docs/errors.md.", ""]
    return "\n".join(lines)
