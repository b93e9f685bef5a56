"""Result files: one self-describing NetCDF-4/HDF5 file per run, written atomically, never overwritten silently.

Variable names, units and long names are defined once, in :data:`VARIABLES`. Complex echoes are stored as real and
imaginary parts (``echo_re``, ``echo_im``) so MATLAB's ``ncread`` and any netCDF reader can open them.
"""

from __future__ import annotations

import json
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
    "range": (("range",), "m", "one-way range of the range bin"),
    "doppler": (("doppler",), "Hz", "Doppler frequency (positive = closing)"),
    "frame": (("frame",), "s", "spectrogram frame centre time"),
    "rd_doppler": (("rd_doppler",), "Hz", "Doppler frequency of the range-Doppler map"),
    "micro_doppler_extent": (("case",), "Hz", "max - min analytic micro-Doppler over scatterers and time"),
    "micro_doppler_rms": (("case",), "Hz", "RCS-weighted rms spread of the analytic micro-Doppler"),
    "spectrogram_extent_20db": (("case",), "Hz", "micro-Doppler spread of the spectrogram within 20 dB of its peak (shipsim.radar.processing.spectrogram_spread)"),
}


#: variables stored as float32 (their precision is far below float32's 6e-8 relative error); everything else, and
#: every coordinate (slow time to microseconds over an hour, range to millimetres at 100 km) stays float64
FLOAT32 = ("echo_re", "echo_im", "raw_re", "raw_im", "doppler_analytic", "spectrogram", "range_doppler")


def to_dataset(result):
    """Build the xarray Dataset of a :class:`shipsim.scenario.RunResult` (names, units and long names from
    :data:`VARIABLES`; coordinates case, dof, slow_time, range, doppler, frame, scatterer with labels, xyz)."""
    import xarray as xr

    cases = result.cases
    data = {
        "motion": np.stack([c.motion for c in cases]),
        "motion_rate": np.stack([c.motion_rate for c in cases]),
        "echo_re": np.stack([c.echo.real for c in cases]),
        "echo_im": np.stack([c.echo.imag for c in cases]),
        "doppler_analytic": np.stack([c.doppler for c in cases]),
        "spectrogram": np.stack([c.spectrogram.power for c in cases]),
        "scatterer_position": result.scatterers.positions,
        "scatterer_rcs": result.scatterers.rcs,
        "micro_doppler_extent": np.array([c.metrics["extent_hz"] for c in cases]),
        "micro_doppler_rms": np.array([c.metrics["rms_hz"] for c in cases]),
        "spectrogram_extent_20db": np.array([c.metrics["spectrogram_extent_20db_hz"] for c in cases]),
    }
    coords = {"case": [c.name for c in cases], "dof": list(DOFS), "slow_time": result.t, "range": result.ranges,
              "doppler": cases[0].spectrogram.doppler, "frame": cases[0].spectrogram.t, "xyz": ["x", "y", "z"],
              "scatterer": np.arange(len(result.scatterers))}
    if cases[0].rd is not None:
        data["range_doppler"] = np.stack([c.rd[1] for c in cases])
        coords["rd_doppler"] = cases[0].rd[0]
    if cases[0].raw is not None:
        data["raw_re"] = np.stack([c.raw.real for c in cases])
        data["raw_im"] = np.stack([c.raw.imag for c in cases])
    ds = xr.Dataset()
    for name, arr in data.items():
        dims, units, long = VARIABLES[name]
        arr = np.asarray(arr)
        if name in FLOAT32:
            arr = arr.astype(np.float32)
        ds[name] = xr.DataArray(arr, dims=dims, attrs={"units": units, "long_name": long})
    for name, val in coords.items():
        attrs = {}
        if name in VARIABLES:
            attrs = {"units": VARIABLES[name][1], "long_name": VARIABLES[name][2]}
        ds = ds.assign_coords({name: xr.DataArray(np.asarray(val), dims=(name,), attrs=attrs)})
    ds = ds.assign_coords(scatterer_label=("scatterer", np.asarray(list(result.scatterers.labels), dtype=str)),
                          case_dofs=("case", np.asarray([",".join(c.dofs) for c in cases], dtype=str)))
    cfg = result.config
    cd = cfg.to_dict() if hasattr(cfg, "to_dict") else {k: v for k, v in cfg.items() if not k.startswith("_")}
    ds.attrs.update({
        "title": f"shipsim run {cd['name']}",
        "software": f"shipsim {__version__}",
        "conventions_doc": "docs/conventions.md",
        "seed": int(cd["seed"]),
        "backend": cd["backend"],
        "resolved_config_json": json.dumps(cd, sort_keys=True),
        "snr_reference_db": result.info["snr_reference_db"],
        "carrier_hz": result.radar.carrier, "prf_hz": result.radar.prf, "wavelength_m": result.radar.wavelength,
        "motion_compensated": int(bool(cd["processing"]["motion_compensation"])),
        "aliasing_warnings": json.dumps(result.info["aliasing"]),
    })
    return ds


def encoding(ds):
    """NetCDF encoding: zlib-compressed (level 1, shuffled) data variables, chunked by case and slow-time blocks."""
    enc = {}
    for name, var in ds.data_vars.items():
        if var.ndim >= 1 and var.size > 1024:
            enc[name] = {"zlib": True, "complevel": 1, "shuffle": True}
    return enc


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
        if overwrite:
            os.replace(tmp, path)
        else:
            try:
                os.link(tmp, path)
            except FileExistsError:
                raise ShipsimError(f"{path}: exists (written by another run meanwhile); pass --overwrite to "
                                   "replace it") from None
            os.unlink(tmp)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def write_dataset(ds, path, overwrite=False):
    """Write a result Dataset as NetCDF-4 (compressed), atomically. Returns the path."""
    return atomic_write(path, lambda tmp: ds.to_netcdf(tmp, engine="h5netcdf", encoding=encoding(ds)), overwrite)


def write_result(result, path, overwrite=False):
    """Write the run's NetCDF file atomically. Returns the path."""
    ds = to_dataset(result)
    return atomic_write(path, lambda tmp: ds.to_netcdf(tmp, engine="h5netcdf", encoding=encoding(ds)), overwrite)


def read_result(path):
    """Open a result file with xarray (loaded into memory)."""
    import xarray as xr

    with xr.open_dataset(path, engine="h5netcdf") as ds:
        return ds.load()
