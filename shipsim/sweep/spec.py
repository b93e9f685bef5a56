"""The sweep file: a base scenario, a grid over config keys, seeds per grid point, products and the executor.

A sweep file is a YAML mapping (docs/sweeps.md has the full reference)::

    name: sweep_sea_state_heading        # store name (default: the file's name)
    base: default                        # a packaged example, a scenario file (relative to this file) or a mapping
    overrides: {duration_s: 10}          # dotted keys applied to the base (Scenario.override)
    grid:                                # product of axes: one store dimension each (named by the key's last part)
      sea.sea_state: [2, 3, 4, 5, 6]
      sea.heading_deg: [0, 30, 60, 90, 120, 150, 180]
    zip:                                 # axes that vary together: one dimension per group, named by the group
      track: {ship.speed_kn: [3, 5, 8], geometry.range_m: [3000, 5000, 8000]}
    seeds: 8                             # replicates per grid point
    seed: 2026                           # root of SeedSequence(seed).spawn(members)
    products: [metrics, spectrogram]     # metrics (always kept), spectrogram, echo (compressed echoes), isar
    spectrogram_cases: [all]             # cases whose spectrograms are kept (default: every case)
    executor: auto                       # auto (local when workers > 1), serial, local
    workers: 2                           # processes of the local executor (default: the machine's cores)
    scheduler: null                      # tcp://host:port of a running Dask scheduler (instead of local)
    limits: {store_gib: 20, hours: 12}   # refuse a larger or longer sweep unless --allow-large

Validation stops at the first problem with one line naming the key path, e.g.
``grid.sea.heading_deg[2]: must be in [-360, 360], got 400``; every grid point is validated as a scenario before
anything runs. Member ``(grid index..., replicate)`` has flat index ``ravel_multi_index`` over the store's shape and
its scenario seed from child ``flat`` of ``SeedSequence(seed).spawn(num_members)``, so a member's result does not
depend on how many workers run the sweep or in which order members finish.
"""

from __future__ import annotations

import itertools
import json
import math
import os
import typing
from dataclasses import dataclass, field
from pathlib import Path

from typing import Annotated, Any, ClassVar, Optional

import annotated_types
import numpy as np
from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, ValidationError, model_validator
from pydantic_core import PydanticCustomError

from ..choices import SWEEP_EXECUTORS, SWEEP_PRODUCTS, SweepExecutor, SweepProduct
from ..config import MAX_SEED, NAME_RE, In, Text, fail as _fail_here
from ..errors import ConfigError, short_repr

TOP_KEYS = ("name", "description", "base", "overrides", "grid", "zip", "seeds", "seed", "products",
            "spectrogram_cases", "executor", "workers", "scheduler", "limits")
PRODUCTS = SWEEP_PRODUCTS
EXECUTORS = SWEEP_EXECUTORS
#: limit name -> default (store size [GiB], estimated wall time [h])
LIMITS = {"store_gib": 20.0, "hours": 12.0}
#: dimension names the store uses itself (a grid axis may not take them)
RESERVED_DIMS = ("seed", "case", "metric", "spectrogram_case", "doppler", "frame", "slow_time", "range_bin",
                 "isar_doppler", "isar_range", "isar_label")
#: config keys a grid may not sweep, and why
FORBIDDEN_KEYS = {"seed": "the member seeds come from SeedSequence(seed).spawn(...): set the sweep's seeds: N and "
                          "seed: ROOT instead",
                  "cases": "the cases are a store dimension: set them in the base scenario"}
#: most members of one sweep, and most grid points (each is planned, every check of ``shipsim validate``, before
#: anything runs: ~10 ms each): both refused from the axis lengths alone, before any point is built
MAX_MEMBERS = 1_000_000
MAX_GRID_POINTS = 10_000
#: scenario keys that name files: a relative path in a sweep file resolves against the sweep file's folder (as a
#: scenario file's own do against its folder); the names the scenario itself knows are left alone
FILE_KEYS = ("ship.rao_table", "ship.scatterers", "ship.hull_mesh", "scene", "ship.hull")


@dataclass(frozen=True)
class Axis:
    """One store dimension: ``dim`` its name, ``keys`` the config keys it sets (one for a product axis, several for
    a zipped group), ``values[k]`` the values of ``keys[k]`` along it, ``coords`` the coordinate name of each key."""

    dim: str
    keys: tuple
    values: tuple
    coords: tuple
    zipped: bool = False

    def __len__(self):
        return len(self.values[0])

    def at(self, i):
        """{config key: value} at index ``i``."""
        return {k: v[i] for k, v in zip(self.keys, self.values)}


@dataclass
class Sweep:
    """A validated sweep. ``base``: the base :class:`shipsim.config.Scenario` (overrides applied); ``axes``: list
    of :class:`Axis` in store order; ``seeds`` replicates; ``seed`` the SeedSequence root."""

    name: str
    description: str
    base: object
    axes: list
    seeds: int
    seed: int
    products: tuple
    spectrogram_cases: tuple
    executor: str
    workers: int | None
    scheduler: str | None
    limits: dict
    source: str | None = None
    raw: dict = field(default_factory=dict)
    #: most range bins of any grid point's receive window (its plan's ``window.num_bins``): the echo product's
    #: ``range_bin`` dimension (a member with fewer is padded); set by :func:`_check_points`
    range_bins: int = 0
    _seeds: np.ndarray | None = field(default=None, repr=False)

    @property
    def grid_shape(self):
        return tuple(len(a) for a in self.axes)

    @property
    def shape(self):
        """Store shape of the per-member variables: (grid axes..., seed)."""
        return self.grid_shape + (self.seeds,)

    @property
    def dims(self):
        return tuple(a.dim for a in self.axes) + ("seed",)

    @property
    def num_members(self):
        return int(np.prod(self.shape))

    @property
    def cases(self):
        return [c[0] for c in self.base.run_cases]

    def index(self, flat):
        """(grid index..., replicate) of member ``flat``."""
        return tuple(int(i) for i in np.unravel_index(flat, self.shape))

    def point_overrides(self, grid_index):
        """{config key: value} of a grid point."""
        d = {}
        for a, i in zip(self.axes, grid_index):
            d.update(a.at(i))
        return d

    def member_seeds(self):
        """Scenario seed of every member [int64, flat order]: child ``flat`` of ``SeedSequence(seed).spawn(n)``,
        its first 64-bit word halved into [0, 2**63)."""
        if self._seeds is None:
            kids = np.random.SeedSequence(self.seed).spawn(self.num_members)
            self._seeds = np.array([int(k.generate_state(1, np.uint64)[0]) >> 1 for k in kids], dtype=np.int64)
        return self._seeds

    def member_overrides(self, flat):
        idx = self.index(flat)
        d = self.point_overrides(idx[:-1])
        d["seed"] = int(self.member_seeds()[flat])
        return d

    def member_config(self, flat):
        """The member's validated scenario (the base with its grid point's keys and its seed)."""
        return self.base.override(self.member_overrides(flat))

    def member_dict(self, flat):
        """The member's scenario as the mapping a worker validates and plans (:func:`member_plan`): the keys the
        base and the member set, plain Python values (picklable; the store keeps it as the config of a member that
        fails before its plan exists)."""
        return self.member_config(flat).model_dump(mode="python", exclude_unset=True)

    def member_provenance(self, flat):
        """The member's resolved scenario as JSON, as its plan's ``provenance`` holds it (the store's
        ``config_json`` of a member whose worker was lost, without planning it here)."""
        return json.dumps(self.member_config(flat).to_dict(), sort_keys=True)

    def label(self, flat):
        """``sea_state=4 heading_deg=30 seed=2``: the member's place in the grid."""
        idx = self.index(flat)
        parts = []
        for a, i in zip(self.axes, idx[:-1]):
            parts += [f"{c}={short_repr(v[i], 30)}" for c, v in zip(a.coords, a.values)]
        return " ".join(parts + [f"seed={idx[-1]}"])

    def to_json(self):
        return json.dumps(self.raw, sort_keys=True, default=str)


def _fail(path, msg):
    raise ConfigError(f"{path}: {msg}" if path else msg)


def member_plan(cfg_dict):
    """The :class:`shipsim.pipeline.plan.Plan` of a member's scenario mapping (:meth:`Sweep.member_dict`), on
    whichever process runs the member: validated and planned here, the sweep's builder, so that the engine reads
    only the plan (its ``provenance`` is the member's resolved scenario, JSON)."""
    from .. import config
    from ..pipeline import build

    return build.plan(config.validate(cfg_dict))


def _keyed_error(e, key, where):
    """Re-label a scenario ConfigError about ``key`` as the sweep file's key path ``where``."""
    msg = str(e)
    if msg.startswith(key + ":"):
        return ConfigError(f"{where}:{msg[len(key) + 1:]}")
    return ConfigError(f"{where}: {msg}")


def _load_base(base, folder):
    from .. import config
    from ..resources import example_path

    if base is None:
        return config.validate({"name": "sweep"})
    if isinstance(base, dict):
        try:
            return config.validate(base)
        except ConfigError as e:
            raise ConfigError(f"base.{e}") from None
    if not isinstance(base, str) or not base:
        _fail("base", f"must be a packaged example name, a scenario file or a mapping, got {short_repr(base)}")
    p = Path(base)
    if not p.is_absolute() and folder is not None:
        p = folder / p
    if p.is_file():
        try:
            return config.load(p)
        except ConfigError as e:
            raise ConfigError(f"base: {e}") from None
    if p.suffix in (".yaml", ".yml") or "/" in base:
        _fail("base", f"scenario file {str(p)!r} not found")
    try:
        return config.load(example_path(base))
    except ConfigError as e:
        raise ConfigError(f"base: {e}") from None


def _key_error(key):
    """The message for a bad config key of overrides/grid/zip (None when it is fine) and the key it names."""
    if not isinstance(key, str) or not key:
        return f"a config key must be a non-empty dotted string, got {short_repr(key)}", ()
    top = key.split(".")[0]
    if top in FORBIDDEN_KEYS:
        return FORBIDDEN_KEYS[top], (key,)
    return None, ()


def _keys(what, group=()):
    """BeforeValidator of a mapping of config keys (``what`` names it in the message): None -> {}."""

    def check(v):
        if v is None:
            return {}
        if not isinstance(v, dict):
            _fail_here(f"must be {what}, got {short_repr(v)}", *group)
        for k in v:
            msg, at = _key_error(k)
            if msg:
                _fail_here(msg, *group, *at)
        return v

    return BeforeValidator(check)


def _axis_values(vals):
    if not isinstance(vals, list):
        _fail_here(f"must be a list of values, got {short_repr(vals)}")
    if not vals:
        _fail_here("must list at least one value, got []")
    seen = {}
    for i, v in enumerate(vals):
        if not (v is None or isinstance(v, (bool, int, float, str))):
            _fail_here(f"must be a number, string, true/false or null, got {short_repr(v)}", i)
        if isinstance(v, float) and not math.isfinite(v):
            _fail_here(f"must be finite, got {short_repr(v)}", i)
        k = (type(v).__name__ if isinstance(v, (bool, str, type(None))) else "num", v)
        if k in seen:
            _fail_here(f"duplicate value {short_repr(v)} (also at [{seen[k]}])", i)
        seen[k] = i
    return vals


def _zip_groups(v):
    if v is None:
        return {}
    if not isinstance(v, dict):
        _fail_here(f"must be a mapping of group names to mappings of config keys to lists, got {short_repr(v)}")
    for gname, group in v.items():
        if not isinstance(gname, str) or not NAME_RE.match(gname) or "." in gname:
            _fail_here("a group name must be a plain name (letters, digits, _ -), got " + short_repr(gname),
                       str(gname))
        if not isinstance(group, dict) or not group:
            _fail_here(f"must be a mapping of config keys to lists of equal length, got {short_repr(group)}", gname)
        _keys("", (gname,)).func(group)
    return v


def _checked(test, what):
    """BeforeValidator: ``test(value)`` true, else ``must be <what>, got <value>``."""

    def check(v):
        if not test(v):
            _fail_here(f"must be {what}, got {short_repr(v)}")
        return v

    return BeforeValidator(check)


def _is_int(v):
    return isinstance(v, int) and not isinstance(v, bool)


def _is_number(v):
    if not isinstance(v, (int, float)) or isinstance(v, bool):
        return False
    try:
        return math.isfinite(v)
    except OverflowError:  # an int beyond any float (10**400)
        return False


def _typed(kind, check):
    """BeforeValidator of a bounded sweep key's type (as config's leaf types check theirs: a bool is no integer, a
    float no integer, a number is finite); its bound is a pydantic constraint on the field (``Field(ge=1)``,
    :func:`shipsim.config.In`). Refused as the error type ``sweep_type``, which :func:`format_error` words with
    the key's bound, as it does the constraint's own errors: ``must be an integer >= 1 (...), got 2.5``."""

    def check_type(v):
        if not check(v):
            raise PydanticCustomError("sweep_type", "must be {kind}", {"kind": kind})
        return v

    check_type.what = kind
    return BeforeValidator(check_type)


#: an int (not a bool, not a float); a finite int or float (not a bool)
Integer = Annotated[int, _typed("an integer", _is_int)]
IntegerOrNull = Optional[Integer]
Number = Annotated[float, _typed("a number", _is_number)]
#: pydantic's error types of a bound (Field(gt=..., ge=..., ...), In(lo, hi))
_BOUND_ERRORS = ("greater_than", "greater_than_equal", "less_than", "less_than_equal")

AxisValues = Annotated[list, BeforeValidator(_axis_values)]


class Limits(BaseModel):
    """Limits of a sweep, refused unless --allow-large: store size [GiB], estimated wall time [h]."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    KNOWN_IN_ORDER: ClassVar[bool] = True
    store_gib: Number = Field(LIMITS["store_gib"], gt=0)
    hours: Number = Field(LIMITS["hours"], gt=0)


class SweepFile(BaseModel):
    """The sweep file's keys (module docstring, docs/sweeps.md), validated like a scenario: one line naming the
    key path. What needs the base scenario (each axis value on it, the cases, every grid point) is checked by
    :func:`validate` after this model."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    name: Annotated[Optional[str], _checked(lambda v: v is None or (isinstance(v, str) and bool(NAME_RE.match(v))),
                                            "a plain file name (letters, digits, . _ -; at most 128 characters)")] \
        = None
    description: Text = ""
    base: Annotated[Any, _checked(lambda v: v is None or isinstance(v, dict) or (isinstance(v, str) and v != ""),
                                  "a packaged example name, a scenario file or a mapping")] = None
    overrides: Annotated[dict[Any, Any], _keys("a mapping of config keys to values")] = {}
    grid: Annotated[dict[Any, AxisValues], _keys("a mapping of config keys to lists of values")] = {}
    zip: Annotated[dict[Any, dict[Any, AxisValues]], BeforeValidator(_zip_groups)] = {}
    seeds: Integer = Field(1, ge=1, description="replicates per grid point")
    seed: Annotated[Integer, In(0, MAX_SEED)] = Field(0, description="the root of the members' SeedSequence")
    products: Annotated[list[SweepProduct], _checked(lambda v: isinstance(v, list) and bool(v),
                                                     f"a non-empty list from {list(PRODUCTS)}")] = ["metrics"]
    spectrogram_cases: Annotated[Optional[list], _checked(lambda v: v is None or (isinstance(v, list) and bool(v)),
                                                          "a non-empty list of case names")] = None
    executor: SweepExecutor = "auto"
    workers: IntegerOrNull = Field(None, ge=1, description=f"the machine's {os.cpu_count()} cores")
    scheduler: Annotated[Optional[str], BeforeValidator(lambda v: v if v is None else check_scheduler(None, v))] \
        = None
    limits: Annotated[Limits, BeforeValidator(lambda v: {} if v is None else v if isinstance(v, (dict, Limits))
                                              else _fail_here(f"must be a mapping with {', '.join(LIMITS)}, got "
                                                              f"{short_repr(v)}"))] = Limits()

    @model_validator(mode="after")
    def _cross(self):
        _layout(self)
        if self.scheduler is not None and self.executor == "serial":
            _fail_here(f"scheduler: given with executor: serial; drop one ({short_repr(self.scheduler)})")
        if self.spectrogram_cases is not None and "spectrogram" not in self.products:
            _fail_here("spectrogram_cases: given without 'spectrogram' in products")
        return self


def _bound_words(meta):
    """``>= 1``, ``> 0``, ``in [0, 9]`` from a key's constraint objects (their values as written)."""
    b = {}
    for m in meta:
        for attr in ("gt", "ge", "lt", "le"):
            if getattr(m, attr, None) is not None and isinstance(m, (annotated_types.BaseMetadata,
                                                                      annotated_types.Interval)):
                b[attr] = getattr(m, attr)
    lo = ("[", b["ge"]) if "ge" in b else ("(", b["gt"]) if "gt" in b else None
    hi = (b["le"], "]") if "le" in b else (b["lt"], ")") if "lt" in b else None
    if lo and hi:
        return f"in {lo[0]}{lo[1]}, {hi[0]}{hi[1]}"
    if lo:
        return f"{'>=' if lo[0] == '[' else '>'} {lo[1]}"
    if hi:
        return f"{'<=' if hi[1] == ']' else '<'} {hi[0]}"
    return ""


def format_error(err):
    """One line from a pydantic ValidationError of :class:`SweepFile`: :func:`shipsim.config.format_error`'s, except
    that a bounded key (:func:`_typed` and a constraint) says its type, bound and meaning (the field's description)
    whichever of them a value breaks: ``seeds: must be an integer >= 1 (replicates per grid point), got 0``."""
    from ..config import field_at, field_metadata, key_path
    from ..config import format_error as scenario_format_error

    e = err.errors(include_url=False)[0]
    if e["type"] == "sweep_type" or e["type"] in _BOUND_ERRORS:
        loc = tuple(e["loc"])
        field, tp = field_at(SweepFile, loc)
        meta = field_metadata(field, tp)
        kind = next((m.func.what for m in meta if isinstance(m, BeforeValidator) and hasattr(m.func, "what")), None)
        if kind is not None:
            null = " or null" if type(None) in typing.get_args(tp) else ""
            note = f" ({field.description})" if field is not None and field.description else ""
            return f"{key_path(loc)}: must be {kind} {_bound_words(meta)}{null}{note}, got {short_repr(e['input'])}"
    return scenario_format_error(err, SweepFile)


def _layout(sf):
    """The store's dimensions of a :class:`SweepFile` (grid axes, then zip groups): a list of (dim, keys, coords,
    zipped); refuses taken names, keys swept twice, zipped keys of unequal lengths and too many members."""
    used, swept, layout = set(RESERVED_DIMS), {}, []
    for key in sf.grid:
        where = f"grid.{key}"
        dim = _short(key)
        if dim in used:
            dim = key.replace(".", "_")
        if dim in used:
            _fail_here(f"{where}: its dimension name {dim!r} is taken; rename with a zip group")
        used.add(dim)
        swept[key] = where
        layout.append((dim, (key,), (dim,), False))
    for gname, group in sf.zip.items():
        gw = f"zip.{gname}"
        if gname in used:
            _fail_here(f"{gw}: the dimension name {gname!r} is taken (by a grid axis or the store itself: "
                       f"{', '.join(RESERVED_DIMS)})")
        used.add(gname)
        first, coords = None, []
        for key, vals in group.items():
            where = f"{gw}.{key}"
            if key in swept:
                _fail_here(f"{where}: already swept by {swept[key]}")
            if first is None:
                first = (key, len(vals))
            elif len(vals) != first[1]:
                _fail_here(f"{where}: has {len(vals)} values, but {gw}.{first[0]} has {first[1]}: zipped keys "
                           "vary together and need equal lengths")
            c = _short(key)
            if c in used:
                c = f"{gname}_{c}"
            if c in used:
                _fail_here(f"{where}: its coordinate name {c!r} is taken")
            used.add(c)
            swept[key] = where
            coords.append(c)
        layout.append((gname, tuple(group), tuple(coords), True))
    # Python integers (np.prod wraps around in int64 and would let a huge grid through)
    points = math.prod([len(sf.grid[k]) for k in sf.grid] + [len(next(iter(g.values()))) for g in sf.zip.values()])
    if points > MAX_GRID_POINTS:
        _fail_here(f"grid: gives {points} grid points, above the limit {MAX_GRID_POINTS} (each is planned and "
                   "checked before anything runs); split the sweep")
    n = points * sf.seeds
    if n > MAX_MEMBERS:
        _fail_here(f"grid: gives {n} members ({points} grid points x {sf.seeds} seeds), above the limit "
                   f"{MAX_MEMBERS}")
    return layout


def _resolve_files(user, folder):
    """A copy of the sweep mapping ``user`` whose relative file paths (:data:`FILE_KEYS`, in ``overrides``,
    ``grid`` and ``zip`` values) are made absolute against ``folder`` (the sweep file's), as ``base:`` is."""
    import copy

    from ..config import HULL_NAMES

    def fix(key, v):
        if (key in FILE_KEYS and isinstance(v, str) and v and v not in ("lcu1610", "hull", *HULL_NAMES)
                and not Path(v).is_absolute()):
            return str((folder / v).resolve())
        return v

    def fix_map(d, prefix=""):
        if not isinstance(d, dict):
            return d
        out = {}
        for k, v in d.items():
            key = f"{prefix}{k}" if isinstance(k, str) else k
            out[k] = fix_map(v, f"{key}.") if isinstance(v, dict) and isinstance(key, str) else fix(key, v)
        return out

    def fix_axes(d):
        if not isinstance(d, dict):
            return d
        return {k: ([fix(k, v) for v in vals] if isinstance(vals, list) else vals) for k, vals in d.items()}

    user = copy.deepcopy(user)
    if isinstance(user.get("overrides"), dict):
        user["overrides"] = fix_map(user["overrides"])
    if isinstance(user.get("grid"), dict):
        user["grid"] = fix_axes(user["grid"])
    if isinstance(user.get("zip"), dict):
        user["zip"] = {g: fix_axes(grp) for g, grp in user["zip"].items()}
    return user


def _check_values(where, key, vals, base):
    """Each value of an axis alone on the base: errors name the value's index."""
    for i, v in enumerate(vals):
        try:
            base.override({key: v})
        except ConfigError as e:
            raise _keyed_error(e, key, f"{where}[{i}]") from None


def _short(key):
    return key.split(".")[-1]


def validate(user, source=None):
    """Validate a sweep mapping (as read from YAML) into a :class:`Sweep`; ``source`` the file (relative paths).
    The keys first (:class:`SweepFile`), then what needs the base scenario: each axis value alone on it (errors
    name the value's index), the cases, and every grid point (:func:`_check_points`)."""
    if not isinstance(user, dict):
        _fail("sweep", f"must be a mapping, got {short_repr(user)}")
    folder = Path(source).resolve().parent if source is not None else None
    if folder is not None:
        user = _resolve_files(user, folder)
    try:
        sf = SweepFile.model_validate(user)
    except ValidationError as e:
        raise ConfigError(format_error(e)) from None
    name = sf.name
    if name is None:
        name = Path(source).stem if source is not None else "sweep"
    base = _load_base(sf.base, folder)
    ov = sf.overrides
    if ov:
        try:
            base = base.override(ov)
        except ConfigError as e:
            raise ConfigError(f"overrides: {e}") from None
    axes = []
    for dim, keys, coords, zipped in _layout(sf):
        values = []
        for key in keys:
            where = f"zip.{dim}.{key}" if zipped else f"grid.{key}"
            vals = tuple(sf.zip[dim][key] if zipped else sf.grid[key])
            _check_values(where, key, vals, base)
            values.append(vals)
        axes.append(Axis(dim, keys, tuple(values), coords, zipped=zipped))
    prods = tuple(p for p in PRODUCTS if p in sf.products or p == "metrics")
    cases = [c[0] for c in base.run_cases]
    sgc = cases if sf.spectrogram_cases is None else sf.spectrogram_cases
    for i, c in enumerate(sgc):
        if c not in cases:
            _fail(f"spectrogram_cases[{i}]", f"must be a case of the base scenario ({cases}), got {short_repr(c)}")
    limits = {k: float(getattr(sf.limits, k)) for k in LIMITS}
    base = _common_window(base, axes)
    sw = Sweep(name, sf.description, base, axes, sf.seeds, sf.seed, prods, tuple(sgc), sf.executor, sf.workers,
               sf.scheduler, limits, None if source is None else str(source))
    sw.raw = {"name": name, "description": sf.description, "base_config": base.to_dict(), "overrides": ov,
              "grid": {k: list(v) for k, v in sf.grid.items()}, "zip": user.get("zip") or {}, "seeds": sf.seeds,
              "seed": sf.seed, "products": list(prods), "spectrogram_cases": list(sgc), "source": sw.source}
    _check_points(sw)
    return sw


def check_scheduler(where, addr):
    """A Dask scheduler address, parsed whole: ``tcp://host:port`` (or tls, ws, wss, ucx), the host a name, an IPv4
    address or a bracketed IPv6 address, the port an integer in [1, 65535]; or ``inproc://...``. Whether it
    answers is checked by :func:`shipsim.sweep.engine.connect` before anything is written."""
    import re

    msg = None
    m = re.match(r"^(tcp|tls|ucx|ws|wss)://(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9](?:[A-Za-z0-9.-]*[A-Za-z0-9])?)"
                 r":([^/\s]*)/?$", addr) if isinstance(addr, str) else None
    if isinstance(addr, str) and re.match(r"^inproc://\S+$", addr):
        return addr
    if m is None:
        msg = f"must be a Dask scheduler address like tcp://host:8786, got {short_repr(addr)}"
    elif not (m.group(3).isdigit() and 1 <= int(m.group(3)) <= 65535):
        msg = f"the port must be an integer in [1, 65535], got {short_repr(m.group(3))} in {short_repr(addr)}"
    if msg:
        if where is None:  # inside SweepFile: the key is its field
            _fail_here(msg)
        _fail(where, msg)
    return addr


def _common_window(base, axes):
    """The base scenario with ``processing.spectrogram_length: auto`` resolved once for the whole sweep (docs/sweeps.md):
    every member keeps one spectrogram geometry (one Doppler and frame axis in the store, comparable metrics), so
    the window is the rule's combination over all grid points of every case's window, sqrt(shortest x longest)
    (:func:`shipsim.pipeline.build.combine_window_rule`: the fastest and the slowest micro-Doppler of the sweep
    broadened alike); an explicit window is kept as given."""
    if base.processing.spectrogram_length != "auto":
        return base
    from ..pipeline import build

    ts, prf, npulses = [], None, None
    for gi in itertools.product(*[range(len(a)) for a in axes]):
        d = {}
        for a, i in zip(axes, gi):
            d.update(a.at(i))
        label = " ".join(f"{k}={short_repr(v, 30)}" for k, v in d.items())
        try:
            point_plan = _plan_of(base.override(d), label)
        except ConfigError:
            return base  # the point is refused with its own message by _check_points
        rule = point_plan.stft.rule
        if rule is None:  # the grid sets the window itself
            return base
        ts += [t for t in (rule["t_lo_s"], rule["t_hi_s"]) if math.isfinite(t)]
        prf, npulses = point_plan.radar.prf, point_plan.num_pulses
    if prf is None:
        return base
    rule = build.combine_window_rule({}, ts, prf, npulses)
    return base.override({"processing.spectrogram_length": int(rule["pulses"])})


def _plan_of(cfg, label):
    """The plan of a grid point (every check of ``shipsim validate``), its errors named by the point."""
    from ..pipeline import build

    try:
        return build.plan(cfg)
    except ConfigError as e:
        raise ConfigError(f"grid point ({label}): {e}") from None


def _check_points(sw):
    """Every grid point as a scenario (cross-key rules see the whole point), and the products' shapes agree."""
    ref = None
    for gi in itertools.product(*[range(len(a)) for a in sw.axes]):
        d = sw.point_overrides(gi)
        label = " ".join(f"{k}={short_repr(v, 30)}" for k, v in d.items())
        try:
            cfg = sw.base.override(d)
        except ConfigError as e:
            raise ConfigError(f"grid point ({label}): {e}") from None
        point_plan = _plan_of(cfg, label)
        sw.range_bins = max(sw.range_bins, point_plan.window.num_bins)
        shp = shapes(point_plan, sw.products)
        if ref is None:
            ref = (label, shp)
        else:
            for k, v in shp.items():
                same = v == ref[1][k] if not isinstance(v, np.ndarray) else (
                    v.shape == ref[1][k].shape and np.array_equal(v, ref[1][k]))
                if not same:
                    _fail(f"grid point ({label})", f"changes the {k} of the record (first grid point "
                                                   f"({ref[0]})): the store holds one {k} for every member; sweep "
                                                   "such keys in separate sweeps, or keep only products: [metrics]")
    sw.raw["_shapes"] = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in ref[1].items()}
    return ref[1]


def shapes(plan, products):
    """What must agree over the grid, from a member's :class:`shipsim.pipeline.plan.Plan`: pulses, the PRF [Hz],
    the echo's slow-time axis (the plan's pulse times ``t`` [s], when kept), and the spectrogram's Doppler [Hz] and
    frame [s] axes (when kept)."""
    out = {"pulses": plan.num_pulses, "prf": float(plan.radar.prf)}
    if "echo" in products:
        out["slow time axis"] = np.asarray(plan.t)
    if "isar" in products:  # one image per case and member: the scenario's isar section, one window
        if plan.isar is None or plan.isar.selection == "sequence":
            _fail("products", "'isar' keeps one ISAR image per case: the base scenario needs isar.enabled: true "
                              "and an isar.selection other than sequence")
        out["isar doppler axis"] = plan.isar.doppler_axis  # the plan's image axes
        out["isar range axis"] = plan.isar.range_axis
    if "spectrogram" in products:
        out["doppler axis"] = np.asarray(plan.stft.doppler)
        out["frame axis"] = np.asarray(plan.stft.frames)
    return out


def load(path):
    """Read and validate a sweep file (:func:`shipsim.yamlio.read_yaml`). Errors: ``FILE: key.path: message``."""
    from ..yamlio import read_yaml

    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: sweep file not found")
    user = read_yaml(path, what="sweep file")
    try:
        return validate(user, source=path)
    except ConfigError as e:
        raise ConfigError(f"{path}: {e}") from None
