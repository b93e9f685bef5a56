"""The sweep's Zarr store: an xarray layout (grid axes..., seed, then each product's own dims), written first as a
template (metadata, coordinates and member seeds; no member data), then filled member by member: every per-member
variable is chunked one member per chunk, so workers write their own chunks and never share one.

Variables (docs/sweeps.md):

* ``metrics`` [grid..., seed, case, metric] float64 -- :data:`METRICS` per case (micro-Doppler extent, rms, ...; the
  roll and pitch mean squares and their exact spectral values for the variance check)
* ``spectrogram`` [grid..., seed, spectrogram_case, doppler, frame] float32 [W] (products: spectrogram)
* ``isar_image`` [grid..., seed, case, isar_doppler, isar_range] float32 [W] and ``isar_truth`` [grid..., seed,
  case, isar_label] (products: isar: one ISAR image per case, with its window, truth and quality)
* ``echo_re``, ``echo_im`` [grid..., seed, case, slow_time, range_bin] float32 [sqrt(W)], ``range_m``
  [grid..., seed, range_bin] (products: echo)
* ``member_seed`` [grid..., seed] int64 -- the member's scenario seed (from SeedSequence(seed).spawn(n))
* ``done`` [grid..., seed] bool -- the done mask: written last, after the member's data
* ``checksum`` [grid..., seed] str -- SHA-256 of the member's data variables as stored ('' when not done):
  ``--resume`` re-runs, and ``sweep-report`` refuses, a done member whose data do not verify (:func:`verify`)
* ``error`` [grid..., seed] str -- '' or the one-line error of a failed member
* ``config_json`` [grid..., seed] str -- the member's resolved scenario (JSON)
* ``software`` [grid..., seed] str -- the versions the member ran with (JSON)
* ``wall_s`` [grid..., seed] float64 -- the member's run time (the one variable that differs between two runs)
"""

from __future__ import annotations

import json
import os
import shutil
import warnings
from pathlib import Path

import numpy as np

from ..errors import ShipsimError, short_repr

#: per-case metrics, in store order
METRICS = ("extent_hz", "rms_hz", "max_abs_hz", "spectrogram_extent_20db_hz", "std_surge", "std_sway", "std_heave",
           "std_roll", "std_pitch", "std_yaw", "msq_roll", "var_model_roll", "msq_var_model_roll", "msq_pitch",
           "var_model_pitch", "msq_var_model_pitch", "snr_reference_db")
METRIC_DOC = {
    "extent_hz": "max - min analytic micro-Doppler [Hz]", "rms_hz": "RCS-weighted rms micro-Doppler spread [Hz]",
    "max_abs_hz": "largest |analytic micro-Doppler| [Hz]",
    "spectrogram_extent_20db_hz": "spectrogram spread within 20 dB of its peak [Hz]",
    "msq_roll": "mean square of the record's roll about zero [rad^2]",
    "var_model_roll": "exact roll variance of the motion model (RunResult.model.variance) [rad^2]",
    "msq_var_model_roll": "variance of msq_roll over random phases, given the model's components [rad^4]",
    "msq_pitch": "mean square of the record's pitch [rad^2]", "var_model_pitch": "exact pitch variance [rad^2]",
    "msq_var_model_pitch": "variance of msq_pitch over random phases [rad^4]",
    "snr_reference_db": "reference SNR of the run [dB]"}
#: variables that differ between two runs of the same sweep by nature (everything else is bit-identical)
VOLATILE = ("wall_s",)
#: 2: a SHA-256 per member (``checksum``) of its data variables, verified on --resume and by sweep-report
FORMAT = 2
#: a member's data variables, in the order its checksum hashes them
DATA_VARS = ("metrics", "spectrogram", "echo_re", "echo_im", "range_m", "isar_image", "isar_truth")
#: the labels of each member's ISAR image (products: isar; shipsim.isar.product): name -> description
ISAR_LABELS = {"start_s": "window start [s]", "length_s": "window length [s]", "centre_s": "window centre [s]",
               "omega_eff_truth": "truth: |Omega_eff| [rad/s]", "omega_eff_data": "|Omega_eff| from the data [rad/s]",
               "view": "truth: view 0 top, 1 side, 2 oblique, 3 none", "normal_x": "truth: image normal x",
               "normal_y": "truth: image normal y", "normal_z": "truth: image normal z",
               "cross_range_resolution": "truth: lambda / (2 |Omega_eff| T) [m]",
               "cross_range_scale": "truth: lambda / (2 |Omega_eff|) [m/Hz]", "contrast": "contrast after autofocus",
               "contrast_unfocused": "contrast before autofocus", "entropy": "Shannon entropy [nats]"}


def _quiet():
    w = warnings.catch_warnings()
    w.__enter__()
    warnings.filterwarnings("ignore", message=".*[Cc]onsolidated metadata.*")
    warnings.filterwarnings("ignore", message=".*StringDType.*")
    warnings.filterwarnings("ignore", message=".*not part of the Zarr format 3.*")
    return w


def is_store(path):
    """True when ``path`` is a sweep store made by shipsim."""
    p = Path(path)
    meta = p / "zarr.json"
    if not meta.is_file():
        return False
    try:
        return "shipsim_sweep" in json.loads(meta.read_text()).get("attributes", {})
    except (OSError, ValueError):
        return False


def identity(sw):
    """What makes two sweeps the same sweep (a store resumes only its own)."""
    return {k: sw.raw[k] for k in ("base_config", "grid", "zip", "seeds", "seed", "products", "spectrogram_cases")}


def template(sw, echo_bins=None):
    """The store's xarray Dataset, lazy (dask) for every per-member variable, with its chunk encoding."""
    import dask.array as da
    import xarray as xr

    from .. import __version__

    shape, dims = sw.shape, sw.dims
    one = (1,) * len(shape)
    cases = sw.cases
    ds = xr.Dataset()
    enc = {}

    def add(name, extra_dims, extra_shape, dtype, fill, attrs):
        ds[name] = (dims + extra_dims, da.full(shape + extra_shape, fill, dtype=dtype,
                                               chunks=one + extra_shape), attrs)
        enc[name] = {"chunks": one + extra_shape}

    add("metrics", ("case", "metric"), (len(cases), len(METRICS)), np.float64, np.nan,
        {"long_name": "per-case metrics of the member (see the metric coordinate's doc attribute)"})
    if "spectrogram" in sw.products:
        sh = sw.raw["_shapes"]
        add("spectrogram", ("spectrogram_case", "doppler", "frame"),
            (len(sw.spectrogram_cases), len(sh["doppler axis"]), len(sh["frame axis"])), np.float32, np.nan,
            {"units": "W", "long_name": "micro-Doppler spectrogram |STFT|^2"})
    if "echo" in sw.products:
        P = sw.raw["_shapes"]["pulses"]
        for part in ("re", "im"):
            add(f"echo_{part}", ("case", "slow_time", "range_bin"), (len(cases), P, echo_bins), np.float32, np.nan,
                {"units": "sqrt(W)", "long_name": f"range-compressed echo, {'real' if part == 're' else 'imaginary'}"
                                                  " part"})
        add("range_m", ("range_bin",), (echo_bins,), np.float64, np.nan,
            {"units": "m", "long_name": "one-way range of the range bin on the first pulse"})
    if "isar" in sw.products:
        sh = sw.raw["_shapes"]
        add("isar_image", ("case", "isar_doppler", "isar_range"),
            (len(cases), len(sh["isar doppler axis"]), len(sh["isar range axis"])), np.float32, np.nan,
            {"units": "W", "long_name": "ISAR image |.|^2 of the case's window (docs/isar.md)"})
        add("isar_truth", ("case", "isar_label"), (len(cases), len(ISAR_LABELS)), np.float64, np.nan,
            {"long_name": "the ISAR image's window, truth and quality (isar_label coordinate, its doc attribute)"})
    add("done", (), (), bool, False, {"long_name": "the member finished and its data are stored (done mask)"})
    ds["checksum"] = (dims, np.full(shape, "", dtype=np.dtypes.StringDType()),
                      {"long_name": "SHA-256 of the member's data variables as stored (" + ", ".join(DATA_VARS)
                                    + ", those present, in that order); '' for a member not done"})
    enc["checksum"] = {"chunks": one}
    add("wall_s", (), (), np.float64, np.nan, {"units": "s", "long_name": "run time of the member (volatile)"})
    sdt = np.dtypes.StringDType()
    for name, long in (("error", "one-line error of a failed member ('' when none)"),
                       ("config_json", "resolved scenario of the member (JSON)"),
                       ("software", "software versions the member ran with (JSON)")):
        ds[name] = (dims, np.full(shape, "", dtype=sdt), {"long_name": long})
        enc[name] = {"chunks": one}
    ds["member_seed"] = (dims, sw.member_seeds().reshape(shape),
                         {"long_name": "scenario seed of the member: child (flat index) of "
                                       "SeedSequence(seed).spawn(members), first 64-bit word >> 1"})
    coords = {}
    for a in sw.axes:
        if a.zipped:
            coords[a.dim] = (a.dim, np.arange(len(a)), {"long_name": f"index of the zipped group {a.dim}"})
        for key, c, vals in zip(a.keys, a.coords, a.values):
            arr = np.asarray(vals)
            if arr.dtype == object:
                arr = np.asarray([str(v) for v in vals])
            coords[c] = (a.dim, arr, {"config_key": key})
    coords["seed"] = ("seed", np.arange(sw.seeds), {"long_name": "replicate index (scenario seed: member_seed)"})
    coords["case"] = ("case", np.asarray(cases))
    coords["metric"] = ("metric", np.asarray(METRICS), {"doc": json.dumps(METRIC_DOC)})
    if "spectrogram" in sw.products:
        sh = sw.raw["_shapes"]
        coords["spectrogram_case"] = ("spectrogram_case", np.asarray(sw.spectrogram_cases))
        coords["doppler"] = ("doppler", np.asarray(sh["doppler axis"]),
                             {"units": "Hz", "long_name": "Doppler frequency (positive = closing)"})
        coords["frame"] = ("frame", np.asarray(sh["frame axis"]), {"units": "s", "long_name": "frame centre time"})
    if "isar" in sw.products:
        sh = sw.raw["_shapes"]
        coords["isar_doppler"] = ("isar_doppler", np.asarray(sh["isar doppler axis"]),
                                  {"units": "Hz", "long_name": "Doppler of the ISAR image (positive = closing)"})
        coords["isar_range"] = ("isar_range", np.asarray(sh["isar range axis"]),
                                {"units": "m", "long_name": "range from the mean-track reference point"})
        coords["isar_label"] = ("isar_label", np.asarray(list(ISAR_LABELS)), {"doc": json.dumps(ISAR_LABELS)})
    if "echo" in sw.products:
        # the plan's pulse times (every grid point's agree: spec.shapes)
        coords["slow_time"] = ("slow_time", np.asarray(sw.raw["_shapes"]["slow time axis"], dtype=float),
                               {"units": "s"})
        coords["range_bin"] = ("range_bin", np.arange(echo_bins))
    sdt = np.dtypes.StringDType()
    coords = {k: (d, v.astype(sdt) if v.dtype.kind == "U" else v, *rest) for k, (d, v, *rest) in
              ((k, (c[0], np.asarray(c[1]), *c[2:])) for k, c in coords.items())}
    ds = ds.assign_coords(coords)
    raw = {k: v for k, v in sw.raw.items() if not k.startswith("_")}
    ds.attrs.update({"shipsim_sweep": FORMAT, "title": f"shipsim sweep {sw.name}", "software": f"shipsim {__version__}",
                     "sweep_json": json.dumps(raw, sort_keys=True, default=str),
                     "identity_json": json.dumps(identity(sw), sort_keys=True, default=str),
                     "layout_doc": "docs/sweeps.md", "dims": json.dumps(list(dims))})
    return ds, enc


def echo_bins(sw):
    """Range bins of the echo product: the most any grid point's receive window needs (smaller ones are padded),
    from the grid points' plans (:attr:`shipsim.sweep.spec.Sweep.range_bins`, found when the sweep was
    validated)."""
    return sw.range_bins


def nbytes(ds):
    """Uncompressed size of the per-member data [bytes]."""
    return int(sum(v.size * (v.dtype.itemsize if v.dtype.kind != "T" else 64) for v in ds.data_vars.values()))


def check_target(path, overwrite, resume):
    """Before any work: an existing store is resumed (--resume), replaced (--overwrite, only a shipsim sweep store)
    or refused."""
    p = Path(path)
    if p.is_symlink() and not resume:
        # --overwrite would delete what the link points at (outside the named path); a new store would be written
        # wherever it points
        raise ShipsimError(f"{p}: is a symbolic link (to {short_repr(os.readlink(p))}); name the store itself, not "
                           "a link to it")
    if p.exists() or p.is_symlink():
        if resume:
            if not is_store(p):
                raise ShipsimError(f"{p}: --resume: not a shipsim sweep store")
            return "resume"
        if not overwrite:
            raise ShipsimError(f"{p}: exists; --resume to continue that sweep, or --overwrite to replace it")
        if not is_store(p):
            raise ShipsimError(f"{p}: --overwrite: exists and is not a shipsim sweep store; refusing to delete it")
        return "replace"
    q = p.parent
    while not q.exists():
        q = q.parent
    if not q.is_dir():
        raise ShipsimError(f"{p}: {q} is a file, not a folder")
    return "new"


def create(sw, path, ds, enc, replace=False):
    """Write the template (metadata, coordinates, member seeds; member chunks absent = pending): into a temporary
    folder beside ``path``, then renamed to it, so that of two sweeps creating one new store one wins and the other
    is refused with one line (a rename onto an existing folder fails) instead of both writing into one store."""
    import tempfile

    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{p.name}.", suffix=".tmp", dir=p.parent))
    w = _quiet()
    try:
        ds.to_zarr(tmp, mode="w", compute=False, encoding=enc, zarr_format=3)
        if replace and p.exists() and is_store(p) and not p.is_symlink():
            shutil.rmtree(p)
        try:
            os.rename(tmp, p)
        except OSError:
            raise ShipsimError(f"{p}: another sweep created this store meanwhile; wait for it, then --resume it (or "
                               "--overwrite to replace it)") from None
    finally:
        w.__exit__(None, None, None)
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)


def open_group(path, mode="r+"):
    import zarr

    w = _quiet()
    try:
        return zarr.open_group(str(path), mode=mode)
    finally:
        w.__exit__(None, None, None)


def check_identity(sw, path):
    g = open_group(path, "r")
    have = json.loads(g.attrs.get("identity_json", "{}"))
    want = json.loads(json.dumps(identity(sw), sort_keys=True, default=str))
    for k in want:
        if have.get(k) != want[k]:
            raise ShipsimError(f"{path}: --resume: the store was made by a different sweep ({k} differs); "
                               "--overwrite to replace it")


def status(path):
    """(done mask, error strings) of a store, as numpy arrays [grid..., seed]."""
    g = open_group(path, "r")
    return np.asarray(g["done"][...], dtype=bool), np.asarray(g["error"][...]).astype(object)


def _digest(arrays):
    """SHA-256 (hex) of a member's data arrays, in :data:`DATA_VARS` order (``arrays``: name -> array as stored)."""
    import hashlib

    h = hashlib.sha256()
    for name in DATA_VARS:
        if name in arrays:
            a = np.ascontiguousarray(arrays[name])
            h.update(name.encode() + str(a.dtype).encode() + repr(a.shape).encode() + a.tobytes())
    return h.hexdigest()


def write_member(path, index, values, group=None):
    """Store one member at ``index`` (grid index..., replicate): its data variables, their checksum, ``done``
    last."""
    g = group if group is not None else open_group(path)
    index = tuple(int(i) for i in index)
    stored = {}
    for name in DATA_VARS + ("error", "config_json", "software", "wall_s"):
        if name in values:
            v = values[name]
            v = v if isinstance(v, str) else np.asarray(v, dtype=g[name].dtype)
            g[name][index] = v
            if name in DATA_VARS:
                stored[name] = v
    done = bool(values.get("done", False))
    g["checksum"][index] = _digest(stored) if done else ""
    g["done"][index] = np.bool_(done)


def _read_each(arr, shape, fill):
    """``arr[...]`` as numpy; where the whole read fails (a damaged chunk), member by member, ``fill`` where one
    fails."""
    try:
        return np.asarray(arr[...])
    except Exception:  # noqa: BLE001 - a truncated or foreign chunk: find which
        out = np.full(shape, fill, dtype=object)
        for idx in np.ndindex(*shape):
            try:
                out[idx] = arr[idx]
            except Exception:  # noqa: BLE001
                pass
        return out


def verify(path):
    """(done mask, damaged) of a store: ``done`` [grid..., seed] bool holds only the members whose data read back
    and match their checksum; ``damaged`` lists the index tuples of members marked done that do not (a chunk
    deleted, truncated or changed). A store without checksums (made before format 2) is refused."""
    g = open_group(path, "r")
    if "checksum" not in g:
        raise ShipsimError(f"{path}: made by an older shipsim (no member checksums, format "
                           f"{g.attrs.get('shipsim_sweep', '?')}); its data cannot be verified: --overwrite to re-run "
                           "it")
    shape = tuple(g["done"].shape)
    done = _read_each(g["done"], shape, False).astype(bool)
    sums = _read_each(g["checksum"], shape, "")
    names = [n for n in DATA_VARS if n in g]
    damaged = []
    for idx in zip(*np.nonzero(done)):
        idx = tuple(int(i) for i in idx)
        try:
            ok = _digest({n: np.asarray(g[n][idx]) for n in names}) == str(sums[idx])
        except Exception:  # noqa: BLE001 - an unreadable chunk is a damaged member
            ok = False
        if not ok:
            done[idx] = False
            damaged.append(idx)
    return done, damaged


def open_dataset(path):
    """The store as an xarray Dataset (lazy)."""
    import xarray as xr

    if not is_store(path):
        raise ShipsimError(f"{path}: not a shipsim sweep store")
    w = _quiet()
    try:
        return xr.open_zarr(str(path), consolidated=True)
    finally:
        w.__exit__(None, None, None)
