"""Result files: one self-describing NetCDF-4/HDF5 file per run, written atomically, never overwritten silently.

Variable names, units and long names are defined once, in :data:`VARIABLES`. Complex echoes are stored as real and
imaginary parts (``echo_re``, ``echo_im``) so MATLAB's ``ncread`` and any netCDF reader (xarray included) can open
them.

* **One writer**: :class:`ResultWriter` writes every result file, streamed block by block by ``shipsim run``
  (``run(cfg, sink=writer)``) or from a run held in memory (:func:`write_result`, which feeds it the same
  blocks).
* **One reader**: :class:`ResultView` opens every result file (read-only, reading only what is indexed): the
  figures and ``shipsim plot`` index it directly; :func:`open_result` is the same, and :func:`read_result`
  loads one into an xarray Dataset through it.
* :func:`to_dataset` builds the xarray Dataset of a run in memory (the Python API; no file).
* :func:`write_netcdf` writes any other NetCDF-4 file of named arrays (the ISAR file of ``shipsim isar``), atomically;
  it and :class:`ResultWriter` store their arrays through the same :func:`put_arrays`.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
import os
import tempfile
from pathlib import Path

import numpy as np

from . import __version__
from .errors import ShipsimError
from .choices import DOFS

#: name -> (dims, units, long name)
VARIABLES = {
    "motion": (("case", "dof", "slow_time"), "m or rad", "ship motion (surge, sway, heave [m]; roll, pitch, yaw [rad])"),
    "motion_rate": (("case", "dof", "slow_time"), "m/s or rad/s", "time derivative of the ship motion"),
    "echo_re": (("case", "slow_time", "range"), "sqrt(W)", "range-compressed echo, real part"),
    "echo_im": (("case", "slow_time", "range"), "sqrt(W)", "range-compressed echo, imaginary part"),
    "raw_re": (("case", "slow_time", "fast_time"), "sqrt(W)", "raw baseband IQ, real part"),
    "raw_im": (("case", "slow_time", "fast_time"), "sqrt(W)", "raw baseband IQ, imaginary part"),
    "doppler_analytic": (("case", "slow_time", "scatterer"), "Hz",
                         "analytic micro-Doppler -(2/lambda) dR/dt per scatterer (NaN when not visible)"),
    "spectrogram": (("case", "doppler", "frame"), "W", "micro-Doppler spectrogram |STFT|^2"),
    "range_doppler": (("case", "rd_doppler", "range"), "W", "range-Doppler map of the first coherent interval"),
    "scatterer_position": (("scatterer", "xyz"), "m", "scatterer positions in the ship body frame"),
    "scatterer": (("scatterer",), "1", "scatterer index (labels in scatterer_label)"),
    "scatterer_rcs": (("scatterer",), "m2", "scatterer radar cross-section"),
    "slow_time": (("slow_time",), "s", "pulse time"),
    "range": (("range",), "m", "one-way range of the range bin (on the first pulse; see range_gate_offset)"),
    "range_gate_offset": (("slow_time",), "m", "shift of the range gate on each pulse: bin k is at range[k] + "
                                               "range_gate_offset"),
    "doppler": (("doppler",), "Hz", "Doppler frequency (positive = closing)"),
    "frame": (("frame",), "s", "spectrogram frame centre time"),
    "rd_doppler": (("rd_doppler",), "Hz", "Doppler frequency of the range-Doppler map"),
    "micro_doppler_extent": (("case",), "Hz", "max - min analytic micro-Doppler over scatterers and time"),
    "micro_doppler_rms": (("case",), "Hz", "RCS-weighted rms spread of the analytic micro-Doppler"),
    "spectrogram_extent_20db": (("case",), "Hz", "micro-Doppler spread of the spectrogram within 20 dB of its peak (shipsim.radar.processing.spectrogram_spread)"),
}


from .isar.product import VARIABLES as _ISAR_VARIABLES  # the ISAR product's variables (numpy only)

VARIABLES.update(_ISAR_VARIABLES)


#: variables stored as float32 (their precision is far below float32's 6e-8 relative error); everything else, and
#: every coordinate (slow time to microseconds over an hour, range to millimetres at 100 km) stays float64
FLOAT32 = ("echo_re", "echo_im", "raw_re", "raw_im", "doppler_analytic", "spectrogram", "range_doppler",
           "isar_image")


#: the variables a run streams block by block (the rest are written when the run ends)
STREAMED = ("echo_re", "echo_im", "raw_re", "raw_im", "doppler_analytic")


def _stored(name, arr):
    arr = np.asarray(arr)
    return arr.astype(np.float32) if name in FLOAT32 else arr


def _json_finite(v):
    """``v`` with every non-finite float turned into None (strict JSON)."""
    if isinstance(v, Mapping):
        return {k: _json_finite(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_json_finite(x) for x in v]
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def result_attrs(result):
    """Global attributes of a result file: title, software, seed, backend, the resolved config (JSON), radar."""
    plan = result.plan
    return {
        "title": f"shipsim run {plan.name}",
        "software": f"shipsim {__version__}",
        "conventions_doc": "docs/conventions.md",
        "seed": int(plan.seed),
        "backend": plan.backend.name,
        "resolved_config_json": plan.provenance,
        "snr_reference_db": result.info["snr_reference_db"],
        "carrier_hz": result.radar.carrier, "prf_hz": result.radar.prf, "wavelength_m": result.radar.wavelength,
        "motion_compensated": int(plan.switches.motion_compensation),
        "ship_speed_m_s": float(plan.motion.speed), "encounter_angle_rad": float(plan.motion.chi),
        "course_rad": float(plan.course),
        "aliasing_warnings": json.dumps(result.info["aliasing"]),
        # the spectrogram's window (chosen by the rule of processing.spectrogram_length: auto, or as given)
        "spectrogram_window_pulses": int(plan.stft.length), "spectrogram_nfft": int(plan.stft.nfft),
        "spectrogram_hop_pulses": int(plan.stft.hop), "spectrogram_window_s": float(plan.stft.length / plan.radar.prf),
        "spectrogram_window_auto": int(plan.stft.auto),
        **({"spectrogram_window_rule_json": json.dumps(_json_finite(plan.stft.rule), sort_keys=True)} if plan.stft.rule
           else {}),
        # sea clutter of the ship's cell (sigma0, area, SCR, CNR), only with sea.clutter on
        **({"clutter_json": json.dumps(result.info["clutter"], sort_keys=True)} if "clutter" in result.info else {}),
    }


def _coords(result):
    """Coordinate name -> values (dimension coordinates first, then the auxiliary ones with their dims)."""
    cases = result.cases
    dims = {"case": np.asarray([c.name for c in cases], dtype=object), "dof": np.asarray(DOFS, dtype=object),
            "slow_time": result.t, "range": result.ranges, "doppler": cases[0].spectrogram.doppler,
            "frame": cases[0].spectrogram.t, "xyz": np.asarray(["x", "y", "z"], dtype=object),
            "scatterer": np.arange(len(result.scatterers))}
    if cases[0].rd is not None:
        dims["rd_doppler"] = cases[0].rd[0]
    if cases[0].isar is not None:  # the ISAR product's axes
        from .isar.product import result_arrays

        dims.update(result_arrays([c.isar for c in cases], result.radar.wavelength)[0])
    aux = {"scatterer_label": ("scatterer", np.asarray(list(result.scatterers.labels), dtype=object)),
           "case_dofs": ("case", np.asarray([",".join(c.dofs) for c in cases], dtype=object)),
           "range_gate_offset": ("slow_time", result.info.get("range_gate_offset", np.zeros(result.t.size)))}
    return dims, aux


def _products(result):
    """Data variables computed at the end of a run: name -> array (no echoes or per-scatterer Doppler)."""
    cases = result.cases
    data = {
        "motion": np.stack([c.motion for c in cases]),
        "motion_rate": np.stack([c.motion_rate for c in cases]),
        "spectrogram": np.stack([c.spectrogram.power for c in cases]),
        "scatterer_position": result.scatterers.positions,
        "scatterer_rcs": result.scatterers.rcs,
        "micro_doppler_extent": np.array([c.metrics["extent_hz"] for c in cases]),
        "micro_doppler_rms": np.array([c.metrics["rms_hz"] for c in cases]),
        "spectrogram_extent_20db": np.array([c.metrics["spectrogram_extent_20db_hz"] for c in cases]),
    }
    if cases[0].rd is not None:
        data["range_doppler"] = np.stack([c.rd[1] for c in cases])
    if cases[0].isar is not None:  # ISAR images and their truth
        from .isar.product import result_arrays

        data.update(result_arrays([c.isar for c in cases], result.radar.wavelength)[1])
    return data


def to_dataset(result):
    """Build the xarray Dataset of an in-memory :class:`shipsim.scenario.RunResult` (names, units and long names
    from :data:`VARIABLES`; coordinates case, dof, slow_time, range, doppler, frame, scatterer with labels, xyz;
    ``range_gate_offset`` [m] per pulse: bin k of pulse p is at ``range[k] + range_gate_offset[p]``)."""
    import xarray as xr

    cases = result.cases
    if cases[0].echo is None:
        raise ValueError("result: its echoes were streamed to a file; open that file with read_result")
    data = _products(result)
    data.update({"echo_re": np.stack([c.echo.real for c in cases]), "echo_im": np.stack([c.echo.imag for c in cases]),
                 "doppler_analytic": np.stack([c.doppler for c in cases])})
    if cases[0].raw is not None:
        data["raw_re"] = np.stack([c.raw.real for c in cases])
        data["raw_im"] = np.stack([c.raw.imag for c in cases])
    ds = xr.Dataset()
    for name, arr in data.items():
        dims, units, long = VARIABLES[name]
        ds[name] = xr.DataArray(_stored(name, arr), dims=dims, attrs={"units": units, "long_name": long})
    dims, aux = _coords(result)
    for name, val in dims.items():
        attrs = {"units": VARIABLES[name][1], "long_name": VARIABLES[name][2]} if name in VARIABLES else {}
        val = np.asarray(val, dtype=str) if np.asarray(val).dtype == object else np.asarray(val)
        ds = ds.assign_coords({name: xr.DataArray(val, dims=(name,), attrs=attrs)})
    for name, (dim, val) in aux.items():
        val = np.asarray(val, dtype=str) if np.asarray(val).dtype == object else np.asarray(val)
        ds = ds.assign_coords({name: (dim, val, {"units": VARIABLES[name][1], "long_name": VARIABLES[name][2]}
                                      if name in VARIABLES else {})})
    ds.attrs.update(result_attrs(result))
    return ds


class ResultWriter:
    """The one writer of result files: echoes and per-scatterer Doppler block by block while the run goes (chunked,
    compressed float32), the products at the end (:func:`write_result` feeds it a run held in memory the same
    way); the file appears under its name only when complete
    (:func:`atomic_write`'s rules: never over an existing file without ``overwrite``; Ctrl-C leaves nothing).

    Use: ``with ResultWriter(path, overwrite) as w: run(cfg, sink=w)``; the orchestrator calls :meth:`define`,
    :meth:`write_block` and :meth:`finish`. Memory stays bounded by one block whatever the record length."""

    #: most compressed chunks waiting to be written (bounds the memory the background compression holds)
    MAX_PENDING = 12

    def __init__(self, path, overwrite=False):
        self.path, self.overwrite = Path(path), overwrite
        self.f = self.tmp = None
        self._pool, self._pending, self._chunk = None, [], None

    def __enter__(self):
        check_writable(self.path, self.overwrite)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        clean_stale(self.path, max_age_s=60.0)
        try:
            fd, self.tmp = tempfile.mkstemp(prefix=f".{self.path.name}.{os.getpid()}.", suffix=".tmp",
                                            dir=self.path.parent)
            os.close(fd)
            import h5netcdf

            with _deferred_sigint():  # a Ctrl-C inside the constructor leaves a half-built File whose __del__ fails
                self.f = h5netcdf.File(self.tmp, "w")
        except BaseException:  # Ctrl-C while opening: __exit__ will not run, so clean up here
            self.__exit__(None, None, None)
            raise
        return self

    def define(self, cases, npulses, nbins, nscat, nraw=None, block=1000):
        """Create the streamed variables: ``cases`` names, ``npulses``, ``nbins``, ``nscat``, raw length."""
        f = self.f
        dims = {"case": len(cases), "slow_time": npulses, "range": nbins, "scatterer": nscat}
        if nraw is not None:
            dims["fast_time"] = nraw
        chunk = min(block, npulses)
        self._chunk = chunk
        # every HDF5 call here (the dimensions and their scales, the variables, their attributes) runs with Ctrl-C
        # held: HDF5 swallows a KeyboardInterrupt raised inside its callbacks, and the run went on to its end
        with _deferred_sigint():
            f.dimensions = dims
            for name in STREAMED:
                if name.startswith("raw") and nraw is None:
                    continue
                vdims, units, long = VARIABLES[name]
                shape = (1, chunk, dims[vdims[2]])
                v = f.create_variable(name, vdims, np.float32, chunks=shape, compression="gzip", compression_opts=1,
                                      shuffle=True)
                v.attrs.update({"units": units, "long_name": long})

    def write_block(self, case, sl, echo, doppler, raw=None):
        """Write one block: ``echo`` [b, nbins] complex, ``doppler`` [b, nscat] [Hz], ``raw`` or None.

        A block that is exactly one chunk is shuffled and deflated in a background thread (zlib releases the GIL,
        so this overlaps the simulation of the next block) and stored with HDF5's direct chunk write: the stored
        bytes are those HDF5's own shuffle + deflate (level 1) filters would write. Other blocks go through
        HDF5's filters."""
        parts = [("echo_re", echo.real), ("echo_im", echo.imag), ("doppler_analytic", doppler)]
        if raw is not None:
            parts += [("raw_re", raw.real), ("raw_im", raw.imag)]
        whole = self._chunk is not None and sl.start % self._chunk == 0 and sl.stop - sl.start == self._chunk
        if not whole:
            with _deferred_sigint():
                for name, a in parts:
                    self.f[name][case, sl] = a.astype(np.float32)
            return
        if self._pool is None:
            from concurrent.futures import ThreadPoolExecutor

            self._pool = ThreadPoolExecutor(max_workers=2, thread_name_prefix="shipsim-deflate")
        for name, a in parts:
            a = np.ascontiguousarray(a, dtype="<f4")
            self._pending.append((name, (case, sl.start, 0), self._pool.submit(_shuffle_deflate, a)))
        self._drain(self.MAX_PENDING)

    def _drain(self, keep):
        """Store the compressed chunks that are ready, in order, and wait for more until at most ``keep`` are
        still pending."""
        with _deferred_sigint():
            while self._pending and (len(self._pending) > keep or self._pending[0][2].done()):
                name, offset, fut = self._pending.pop(0)
                self.f[name]._h5ds.id.write_direct_chunk(offset, fut.result())

    def _close_pool(self):
        if self._pool is not None:
            for *_, fut in self._pending:
                fut.cancel()
            self._pool.shutdown(wait=True)
        self._pool, self._pending = None, []

    def finish(self, result):
        """Write the products, coordinates and attributes of ``result``, close, and move the file in place."""
        self._drain(0)
        self._close_pool()
        f = self.f
        dims, aux = _coords(result)
        coords = {name: ((name,), val, variable_attrs(name)) for name, val in dims.items()}
        coords.update({name: ((dim,), val, variable_attrs(name)) for name, (dim, val) in aux.items()})
        data = {name: (VARIABLES[name][0], _stored(name, arr), variable_attrs(name))
                for name, arr in _products(result).items()}
        with _deferred_sigint():
            put_arrays(f, coords, data)
            f.attrs.update(result_attrs(result))
            f.attrs["coordinates"] = " ".join(aux)  # auxiliary coordinates, as xarray writes them
            f.close()
        self.f = None
        os.chmod(self.tmp, 0o666 & ~_umask())
        _publish(self.tmp, self.path, self.overwrite)
        self.tmp = None
        return self.path

    def __exit__(self, *exc):
        self._close_pool()
        if self.f is not None:
            try:
                self.f.close()
            except Exception:  # noqa: BLE001 - closing a half-written file after an error
                pass
        if self.tmp is not None and os.path.exists(self.tmp):
            os.unlink(self.tmp)
        return False


def _shuffle_deflate(a):
    """The bytes HDF5's shuffle and deflate (level 1) filters store for the chunk ``a`` (C order, little-endian):
    the i-th bytes of all elements, for each i, then zlib level 1."""
    import zlib

    b = np.frombuffer(a.tobytes(), np.uint8).reshape(-1, a.dtype.itemsize).T.tobytes()
    return zlib.compress(b, 1)


def _publish(tmp, path, overwrite):
    """Move a finished temporary file to ``path``: os.replace with ``overwrite``, else an atomic create-if-absent
    (os.link) that never replaces a file."""
    if overwrite:
        os.replace(tmp, path)
        return
    try:
        os.link(tmp, path)
    except FileExistsError:
        raise ShipsimError(f"{path}: exists (written by another run meanwhile); pass --overwrite to replace it") \
            from None
    os.unlink(tmp)


def check_writable(path, overwrite):
    """Refuse to overwrite an existing file unless ``overwrite`` (one-line error)."""
    path = Path(path)
    if path.exists() and not overwrite:
        raise ShipsimError(f"{path}: exists; pass --overwrite to replace it")
    if path.exists() and not path.is_file():
        raise ShipsimError(f"{path}: exists and is not a regular file")


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


def clean_stale(path, max_age_s=0.0):
    """Remove temporaries ``.NAME.*.tmp`` of ``path`` left by a killed writer (older than ``max_age_s`` [s] and
    not held by a live process of this user). Returns how many were removed."""
    import time

    path = Path(path)
    n = 0
    if not path.parent.is_dir():
        return 0
    for q in path.parent.glob(f".{path.name}.*.tmp"):
        try:
            pid = int(q.name[len(path.name) + 2:].split(".")[0])
        except ValueError:
            pid = None
        alive = False
        if pid is not None:
            try:
                os.kill(pid, 0)
                alive = pid != os.getpid()
            except OSError:
                alive = False
        try:
            if not alive and time.time() - q.stat().st_mtime >= max_age_s:
                q.unlink()
                n += 1
        except OSError:
            pass
    return n


class _deferred_sigint:
    """Hold Ctrl-C while a C-level writer runs (HDF5 swallows a KeyboardInterrupt raised inside its callbacks),
    then raise it at once when the writer returns. Only in the main thread; elsewhere a no-op."""

    def __enter__(self):
        import signal
        import threading

        self.hit, self.old = False, None
        if threading.current_thread() is threading.main_thread():
            def handler(signum, frame):
                self.hit = True
            self.old = signal.signal(signal.SIGINT, handler)
        return self

    def __exit__(self, *exc):
        import signal

        if self.old is not None:
            signal.signal(signal.SIGINT, self.old)
        if self.hit:
            raise KeyboardInterrupt
        return False


def atomic_write(path, writer, overwrite=False):
    """Write through ``writer(tmp_path)`` to a temporary file in the same folder, then move it to ``path``.

    Without ``overwrite`` the final name is created with ``os.link`` (atomic create-if-absent: of two writers racing
    for one name, one wins and the other gets a one-line error; nothing is replaced). With ``overwrite`` it is
    ``os.replace``. A crash or Ctrl-C leaves no half-written file under the final name and removes the temporary;
    the file mode follows the umask (0666 & ~umask)."""
    path = Path(path)
    check_writable(path, overwrite)
    path.parent.mkdir(parents=True, exist_ok=True)
    clean_stale(path, max_age_s=60.0)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.{os.getpid()}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        with _deferred_sigint():
            writer(tmp)
        os.chmod(tmp, 0o666 & ~_umask())
        _publish(tmp, path, overwrite)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def variable_attrs(name):
    """The ``units`` and ``long_name`` attributes of variable ``name`` (from :data:`VARIABLES`); {} for a name
    it does not define."""
    if name not in VARIABLES:
        return {}
    return {"units": VARIABLES[name][1], "long_name": VARIABLES[name][2]}


#: data variables of more elements than this are stored compressed (gzip level 1 with shuffle); smaller ones, text
#: and every coordinate are stored as they are
COMPRESS_ABOVE = 1024


def _is_text(values):
    return values.dtype == object or values.dtype.kind == "U"


def _put_variable(f, name, dims, values, attrs, compress):
    """Create variable ``name`` over ``dims`` in the open h5netcdf file ``f`` and store ``values`` (text, numpy
    object or unicode strings: as variable-length UTF-8 strings; numbers: in their own dtype, gzip-compressed when
    ``compress`` and over :data:`COMPRESS_ABOVE` elements), with attributes ``attrs``."""
    import h5py

    values = np.asarray(values)
    text = _is_text(values)
    big = compress and values.size > COMPRESS_ABOVE and not text
    v = f.create_variable(name, tuple(dims), h5py.string_dtype() if text else values.dtype,
                          compression="gzip" if big else None, compression_opts=1 if big else None, shuffle=big)
    v[...] = values.astype(object) if text else values
    if attrs:
        v.attrs.update(attrs)
    return v


def put_arrays(f, coords, data):
    """Store named arrays in the open, writable h5netcdf file ``f``: ``coords`` and ``data`` map name ->
    (dims, values, attrs): ``dims`` a tuple of dimension names, one per axis of ``values``, ``attrs`` a dict of the
    variable's attributes. The dimensions ``f`` lacks are created first, in the order they first appear (coordinates
    first), sized by the arrays; a dimension's size must agree everywhere (ValueError). Then the coordinates (a
    variable named as its one dimension is that dimension's coordinate), stored uncompressed, then the data
    variables (compressed when large: :func:`_put_variable`). Text (object or unicode arrays) is stored as
    variable-length strings."""
    items = [(name, spec, False) for name, spec in coords.items()] + [(name, spec, True) for name, spec in data.items()]
    sizes = {}
    for name, (dims, values, _), _ in items:
        shape = np.shape(values)
        if len(dims) != len(shape):
            raise ValueError(f"{name}: {len(shape)}-d array over {len(dims)} dimensions {tuple(dims)}")
        for d, n in zip(dims, shape):
            have = sizes.setdefault(d, f.dimensions[d].size if d in f.dimensions else n)
            if have != n:
                raise ValueError(f"{name}: dimension {d} of size {n}, but {have} elsewhere")
    for d, n in sizes.items():
        if d not in f.dimensions:
            f.dimensions[d] = n
    for name, (dims, values, attrs), compress in items:
        _put_variable(f, name, dims, values, attrs, compress)


def write_netcdf(path, coords, data, attrs=None, overwrite=False):
    """Write a NetCDF-4 file of named arrays at ``path``, atomically (:func:`atomic_write`'s rules: never over an
    existing file unless ``overwrite``; a crash or Ctrl-C leaves nothing under the name). ``coords`` and ``data``:
    name -> (dims, values, attrs), stored by :func:`put_arrays` (text as variable-length strings, large data
    variables compressed); ``attrs``: the global attributes. Returns the path."""

    def write(tmp):
        import h5netcdf

        with h5netcdf.File(tmp, "w") as f:
            put_arrays(f, coords, data)
            f.attrs.update(attrs or {})

    return atomic_write(path, write, overwrite)


def write_result(result, path, overwrite=False):
    """Write the result file of a run held in memory (a :class:`shipsim.scenario.RunResult` whose cases keep their
    echoes), through :class:`ResultWriter` block by block as ``shipsim run`` streams it: the same file, atomic,
    refused over an existing one unless ``overwrite``. Returns the path."""
    cases = result.cases
    if cases[0].echo is None or cases[0].doppler is None:
        raise ValueError("result: its echoes were streamed to a file; open that file with read_result")
    npulses = len(result.t)
    block = int(result.plan.block_pulses)
    raw = cases[0].raw
    with ResultWriter(path, overwrite) as w:
        w.define([c.name for c in cases], npulses, len(result.ranges), len(result.scatterers),
                 None if raw is None else raw.shape[1], block)
        for k, c in enumerate(cases):
            for start in range(0, npulses, block):
                sl = slice(start, min(npulses, start + block))
                w.write_block(k, sl, c.echo[sl], c.doppler[sl], None if c.raw is None else c.raw[sl])
        return w.finish(result)


def _decode(a):
    a = np.asarray(a)
    if a.dtype == object or a.dtype.kind == "S":
        return np.asarray([x.decode() if isinstance(x, bytes) else str(x) for x in a.ravel()], dtype=str).reshape(
            a.shape)
    return a


class _Values:
    def __init__(self, a):
        self.values = _decode(a)


class _Variable:
    def __init__(self, v):
        self._v = v

    @property
    def attrs(self):
        """The variable's attributes (read when asked: h5netcdf takes ~1 ms per variable, and the figures index
        28 variables without needing them)."""
        return dict(self._v.attrs)

    @property
    def dims(self):
        return tuple(self._v.dimensions)

    def __getitem__(self, key):
        return _Values(self._v[key])

    @property
    def values(self):
        return _decode(self._v[...])


class ResultView:
    """A result file opened read-only: the one reader of result files (the figures of ``shipsim run``,
    ``shipsim plot`` and :func:`read_result` go through it), without xarray: ``view["name"][index].values``,
    ``view["name"].values``, ``view.sizes``, ``view.attrs``, ``"name" in view``, ``view.coords``,
    :meth:`to_dataset`. Reads only what is indexed. A context manager (closes the file)."""

    def __init__(self, path):
        import h5netcdf

        self._f = h5netcdf.File(path, "r")
        self.attrs = dict(self._f.attrs)
        self.sizes = {k: d.size for k, d in self._f.dimensions.items()}

    def __getitem__(self, name):
        return _Variable(self._f[name])

    def __contains__(self, name):
        return name in self._f.variables

    @property
    def variables(self):
        """Names of every stored variable."""
        return list(self._f.variables)

    @property
    def coords(self):
        """Coordinate names: the dimension variables and the auxiliary coordinates (global ``coordinates``)."""
        aux = str(self.attrs.get("coordinates", "")).split()
        return set(self.sizes) & set(self._f.variables) | set(aux)

    def to_dataset(self):
        """Everything in the file as an xarray Dataset, loaded into memory (variables with their dims and
        attributes, the coordinates as coordinates, the global attributes but ``coordinates``)."""
        import xarray as xr

        coords = self.coords
        data, co = {}, {}
        for name in self.variables:
            v = self[name]
            (co if name in coords else data)[name] = xr.Variable(v.dims, v.values, v.attrs)
        attrs = {k: v for k, v in self.attrs.items() if k != "coordinates"}
        return xr.Dataset(data, coords=co, attrs=attrs)

    def close(self):
        self._f.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


def open_result(path):
    """Open a result file read-only (:class:`ResultView`; a context manager, data read when indexed). A missing or
    unreadable file is one line: :class:`shipsim.errors.ShipsimError` naming it (the command line's rule)."""
    from pathlib import Path

    from .errors import ShipsimError

    path = Path(path)
    if not path.is_file():
        raise ShipsimError(f"{path}: result file not found")
    try:
        return ResultView(path)
    except Exception as e:  # noqa: BLE001 - any reader failure is a bad file
        raise ShipsimError(f"{path}: not a shipsim result file ({type(e).__name__})") from None


def read_result(path):
    """A result file as an xarray Dataset, loaded into memory (read through :class:`ResultView`)."""
    with ResultView(path) as v:
        return v.to_dataset()
