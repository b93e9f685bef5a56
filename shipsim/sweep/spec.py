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
    products: [metrics, spectrogram]     # metrics (always kept), spectrogram, echo (compressed echoes)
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
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ConfigError, short_repr

TOP_KEYS = ("name", "description", "base", "overrides", "grid", "zip", "seeds", "seed", "products",
            "spectrogram_cases", "executor", "workers", "scheduler", "limits")
PRODUCTS = ("metrics", "spectrogram", "echo")
EXECUTORS = ("auto", "serial", "local")
#: limit name -> default (store size [GiB], estimated wall time [h])
LIMITS = {"store_gib": 20.0, "hours": 12.0}
#: dimension names the store uses itself (a grid axis may not take them)
RESERVED_DIMS = ("seed", "case", "metric", "spectrogram_case", "doppler", "frame", "slow_time", "range_bin")
#: config keys a grid may not sweep, and why
FORBIDDEN_KEYS = {"seed": "the member seeds come from SeedSequence(seed).spawn(...): set the sweep's seeds: N and "
                          "seed: ROOT instead",
                  "cases": "the cases are a store dimension: set them in the base scenario"}
MAX_MEMBERS = 10_000_000
MAX_SEED = 2**63 - 1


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


def _scalar(v):
    return v is None or isinstance(v, (bool, int, float, str))


def _axis_values(where, vals):
    if not isinstance(vals, list):
        _fail(where, f"must be a list of values, got {short_repr(vals)}")
    if not vals:
        _fail(where, "must list at least one value, got []")
    for i, v in enumerate(vals):
        if not _scalar(v):
            _fail(f"{where}[{i}]", f"must be a number, string, true/false or null, got {short_repr(v)}")
        if isinstance(v, float) and not math.isfinite(v):
            _fail(f"{where}[{i}]", f"must be finite, got {short_repr(v)}")
    seen = {}
    for i, v in enumerate(vals):
        k = (type(v).__name__ if isinstance(v, (bool, str, type(None))) else "num", v)
        if k in seen:
            _fail(f"{where}[{i}]", f"duplicate value {short_repr(v)} (also at [{seen[k]}])")
        seen[k] = i
    return tuple(vals)


def _check_key(where, key, base):
    if not isinstance(key, str) or not key:
        _fail(where, f"a config key must be a non-empty dotted string, got {short_repr(key)}")
    top = key.split(".")[0]
    if top in FORBIDDEN_KEYS:
        _fail(f"{where}.{key}", FORBIDDEN_KEYS[top])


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
    """Validate a sweep mapping (as read from YAML) into a :class:`Sweep`; ``source`` the file (relative paths)."""
    import os

    if not isinstance(user, dict):
        _fail("sweep", f"must be a mapping, got {short_repr(user)}")
    for k in user:
        if k not in TOP_KEYS:
            _fail(str(k), f"unknown key (known: {', '.join(sorted(TOP_KEYS))})")
    folder = Path(source).resolve().parent if source is not None else None
    name = user.get("name")
    if name is None:
        name = Path(source).stem if source is not None else "sweep"
    from ..config import NAME_RE

    if not isinstance(name, str) or not NAME_RE.match(name):
        _fail("name", f"must be a plain file name (letters, digits, . _ -; at most 128 characters), got "
                      f"{short_repr(name)}")
    desc = user.get("description", "")
    if not isinstance(desc, str):
        _fail("description", f"must be a string, got {short_repr(desc)}")
    base = _load_base(user.get("base"), folder)
    ov = user.get("overrides") or {}
    if not isinstance(ov, dict):
        _fail("overrides", f"must be a mapping of config keys to values, got {short_repr(ov)}")
    for k in ov:
        _check_key("overrides", k, base)
    if ov:
        try:
            base = base.override(ov)
        except ConfigError as e:
            raise ConfigError(f"overrides: {e}") from None
    axes, used, keys_seen = [], set(RESERVED_DIMS), {}
    grid = user.get("grid") or {}
    if not isinstance(grid, dict):
        _fail("grid", f"must be a mapping of config keys to lists of values, got {short_repr(grid)}")
    for key, vals in grid.items():
        _check_key("grid", key, base)
        where = f"grid.{key}"
        vals = _axis_values(where, vals)
        _check_values(where, key, vals, base)
        dim = _short(key)
        if dim in used:
            dim = key.replace(".", "_")
        if dim in used:
            _fail(where, f"its dimension name {dim!r} is taken; rename with a zip group")
        used.add(dim)
        keys_seen[key] = where
        axes.append(Axis(dim, (key,), (vals,), (dim,)))
    zipped = user.get("zip") or {}
    if not isinstance(zipped, dict):
        _fail("zip", f"must be a mapping of group names to mappings of config keys to lists, got "
                     f"{short_repr(zipped)}")
    for gname, group in zipped.items():
        gw = f"zip.{gname}"
        if not isinstance(gname, str) or not NAME_RE.match(gname) or "." in gname:
            _fail(gw, "a group name must be a plain name (letters, digits, _ -), got " + short_repr(gname))
        if gname in used:
            _fail(gw, f"the dimension name {gname!r} is taken (by a grid axis or the store itself: "
                      f"{', '.join(RESERVED_DIMS)})")
        if not isinstance(group, dict) or not group:
            _fail(gw, f"must be a mapping of config keys to lists of equal length, got {short_repr(group)}")
        used.add(gname)
        keys, values, coords, n0 = [], [], [], None
        for key, vals in group.items():
            _check_key(gw, key, base)
            where = f"{gw}.{key}"
            if key in keys_seen:
                _fail(where, f"already swept by {keys_seen[key]}")
            vals = _axis_values(where, vals)
            if n0 is None:
                n0 = (key, len(vals))
            elif len(vals) != n0[1]:
                _fail(where, f"has {len(vals)} values, but {gw}.{n0[0]} has {n0[1]}: zipped keys vary together "
                             "and need equal lengths")
            _check_values(where, key, vals, base)
            c = _short(key)
            if c in used:
                c = f"{gname}_{c}"
            if c in used:
                _fail(where, f"its coordinate name {c!r} is taken")
            used.add(c)
            keys_seen[key] = where
            keys.append(key)
            values.append(vals)
            coords.append(c)
        axes.append(Axis(gname, tuple(keys), tuple(values), tuple(coords), zipped=True))
    seeds = user.get("seeds", 1)
    if isinstance(seeds, bool) or not isinstance(seeds, int) or seeds < 1:
        _fail("seeds", f"must be an integer >= 1 (replicates per grid point), got {short_repr(seeds)}")
    seed = user.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= MAX_SEED:
        _fail("seed", f"must be an integer in [0, {MAX_SEED}] (the root of the members' SeedSequence), got "
                      f"{short_repr(seed)}")
    n = int(np.prod([len(a) for a in axes] + [seeds]))
    if n > MAX_MEMBERS:
        _fail("grid", f"gives {n} members (grid points x seeds), above the limit {MAX_MEMBERS}")
    prods = user.get("products", ["metrics"])
    if not isinstance(prods, list) or not prods:
        _fail("products", f"must be a non-empty list from {list(PRODUCTS)}, got {short_repr(prods)}")
    for i, p in enumerate(prods):
        if p not in PRODUCTS:
            _fail(f"products[{i}]", f"must be one of {list(PRODUCTS)}, got {short_repr(p)}")
    prods = tuple(p for p in PRODUCTS if p in prods or p == "metrics")
    cases = [c[0] for c in base.run_cases]
    sgc = user.get("spectrogram_cases")
    if sgc is None:
        sgc = cases
    elif "spectrogram" not in prods:
        _fail("spectrogram_cases", "given without 'spectrogram' in products")
    if not isinstance(sgc, list) or not sgc:
        _fail("spectrogram_cases", f"must be a non-empty list of case names, got {short_repr(sgc)}")
    for i, c in enumerate(sgc):
        if c not in cases:
            _fail(f"spectrogram_cases[{i}]", f"must be a case of the base scenario ({cases}), got {short_repr(c)}")
    ex = user.get("executor", "auto")
    if ex not in EXECUTORS:
        _fail("executor", f"must be one of {list(EXECUTORS)}, got {short_repr(ex)}")
    workers = user.get("workers")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        _fail("workers", f"must be an integer >= 1 or null (the machine's {os.cpu_count()} cores), got "
                         f"{short_repr(workers)}")
    sched = user.get("scheduler")
    if sched is not None:
        check_scheduler("scheduler", sched)
        if ex == "serial":
            _fail("scheduler", f"given with executor: serial; drop one ({short_repr(sched)})")
    lim = user.get("limits") or {}
    if not isinstance(lim, dict):
        _fail("limits", f"must be a mapping with {', '.join(LIMITS)}, got {short_repr(lim)}")
    limits = dict(LIMITS)
    for k, v in lim.items():
        if k not in LIMITS:
            _fail(f"limits.{k}", f"unknown key (known: {', '.join(LIMITS)})")
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
            _fail(f"limits.{k}", f"must be a number > 0, got {short_repr(v)}")
        limits[k] = float(v)
    sw = Sweep(name, desc, base, axes, seeds, seed, prods, tuple(sgc), ex, workers, sched, limits,
               None if source is None else str(source))
    sw.raw = {"name": name, "description": desc, "base_config": base.to_dict(), "overrides": ov,
              "grid": {k: list(v) for k, v in grid.items()}, "zip": zipped, "seeds": seeds, "seed": seed,
              "products": list(prods), "spectrogram_cases": list(sgc), "source": sw.source}
    _check_points(sw)
    return sw


def check_scheduler(where, addr):
    """A Dask scheduler address: ``tcp://host:port`` (or tls://, inproc://, ucx://)."""
    import re

    if not isinstance(addr, str) or not re.match(r"^(tcp|tls|inproc|ucx|ws|wss)://[^\s]+$", addr):
        _fail(where, f"must be a Dask scheduler address like tcp://host:8786, got {short_repr(addr)}")
    return addr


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
        shp = shapes(_plan_of(cfg, label), sw.products)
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
    """What must agree over the grid, from a member's :class:`shipsim.pipeline.plan.Plan`: pulses, the PRF [Hz]
    (the slow-time axis), and the spectrogram's Doppler [Hz] and frame [s] axes (when kept)."""
    out = {"pulses": plan.num_pulses, "prf": float(plan.radar.prf)}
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
