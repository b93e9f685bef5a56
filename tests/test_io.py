"""Result files: write a run to NetCDF-4 and read it back (needs every run-time dependency of the writer)."""

import numpy as np

from shipsim import io, scenario
from helpers import quick_config


def test_result_file_round_trip(tmp_path):
    cfg = quick_config({"duration_s": 0.2, "radar": {"noise": False}, "outputs": {"figures": False}})
    res = scenario.run(cfg)
    p = io.write_result(res, tmp_path / "x.nc")
    ds = io.read_result(p)
    c = res.cases[0]
    # echoes are stored as float32 (docs/benchmarks.md: their precision is far below float32's)
    assert ds["echo_re"].dtype == np.float32
    np.testing.assert_array_equal(ds["echo_re"].values[0], c.echo.real.astype(np.float32))
    np.testing.assert_array_equal(ds["echo_im"].values[0], c.echo.imag.astype(np.float32))
    assert ds["slow_time"].dtype == np.float64 and ds["range"].dtype == np.float64
    np.testing.assert_array_equal(ds["slow_time"].values, res.t)
    assert ds["echo_re"].attrs["units"] == "sqrt(W)"
    assert ds.attrs["seed"] == cfg.seed
    assert list(ds["scatterer_label"].values[:2]) == list(res.scatterers.labels[:2])


def test_one_writer_one_reader_and_the_file_stays_xarray_readable(tmp_path):
    """write_result (a run in memory) and a streamed run write the same file through ResultWriter; read_result
    (through ResultView) gives what to_dataset holds in memory and what xarray reads from the file itself; the
    file is refused over an existing one without overwrite, and replaced with it."""
    import pytest
    import xarray as xr

    from shipsim.errors import ShipsimError
    from shipsim.pipeline.run import run

    cfg = quick_config({"duration_s": 1.5, "radar": {"prf_hz": 1000.0}, "outputs": {"figures": False,
                                                                                     "raw_iq": True}})
    res = scenario.run(cfg)
    mem = io.to_dataset(res)
    io.write_result(res, tmp_path / "mem.nc")
    with io.ResultWriter(tmp_path / "s.nc") as w:  # 1500 pulses: one whole chunk of 1000 and a partial one
        run(cfg, sink=w)
    a, b = io.read_result(tmp_path / "mem.nc"), io.read_result(tmp_path / "s.nc")
    with xr.open_dataset(tmp_path / "s.nc", engine="h5netcdf") as x:
        x = x.load()
    assert set(a.variables) == set(b.variables) == set(mem.variables) == set(x.variables)
    assert set(a.coords) == set(b.coords) == set(mem.coords) == set(x.coords)
    for name in mem.variables:
        for ds in (a, b, x):
            np.testing.assert_array_equal(ds[name].values, mem[name].values, err_msg=name)
            assert ds[name].dims == mem[name].dims, name
            assert ds[name].attrs.get("units") == mem[name].attrs.get("units"), name
            assert ds[name].attrs.get("long_name") == mem[name].attrs.get("long_name"), name
    for ds in (a, b, x):
        assert set(ds.attrs) == set(mem.attrs)
        assert ds.attrs["resolved_config_json"] == mem.attrs["resolved_config_json"]
    with pytest.raises(ShipsimError, match="exists; pass --overwrite"):
        io.write_result(res, tmp_path / "mem.nc")
    (tmp_path / "old.nc").write_text("old")
    io.write_result(res, tmp_path / "old.nc", overwrite=True)
    np.testing.assert_array_equal(io.read_result(tmp_path / "old.nc")["echo_re"].values, mem["echo_re"].values)
    assert not list(tmp_path.glob(".*.tmp"))


def test_streamed_file_equals_the_in_memory_file(tmp_path):
    """Whole-chunk blocks are deflated in background threads and stored with direct chunk writes; the file reads
    back exactly as the in-memory run holds it, and each chunk holds the bytes HDF5's own filters would store."""
    import h5py

    from shipsim.pipeline.run import run

    cfg = quick_config({"duration_s": 2.5, "radar": {"prf_hz": 1000.0}, "outputs": {"figures": False,
                                                                                     "raw_iq": True}})
    mem = io.to_dataset(scenario.run(cfg))
    with io.ResultWriter(tmp_path / "s.nc") as w:  # 2500 pulses: two whole chunks of 1000 and a partial one
        run(cfg, sink=w)
    st = io.read_result(tmp_path / "s.nc")
    for name in ("echo_re", "echo_im", "doppler_analytic", "raw_re", "raw_im"):
        np.testing.assert_array_equal(st[name].values, mem[name].values, err_msg=name)
    with h5py.File(tmp_path / "s.nc") as f, h5py.File(tmp_path / "ref.h5", "w") as g:
        v = f["echo_re"]
        assert v.chunks[1] == 1000 and v.compression == "gzip" and v.shuffle
        ref = g.create_dataset("x", v.shape, np.float32, chunks=v.chunks, compression="gzip", compression_opts=1,
                               shuffle=True)
        ref[...] = v[...]
        for c in range(v.shape[0]):
            for s in range(0, v.shape[1], 1000):
                assert v.id.read_direct_chunk((c, s, 0)) == ref.id.read_direct_chunk((c, s, 0))


def test_write_netcdf_writes_named_arrays_atomically(tmp_path):
    """io.write_netcdf, the one general NetCDF writer (the ISAR file's and, through put_arrays, the result
    file's): dimensions in order of first appearance, sized by the arrays; text as variable-length strings; large
    data variables compressed, coordinates and small ones not; dtypes kept; atomic_write's rules (refused over an
    existing file without overwrite, no temporary left, replaced with it); a dimension of two sizes refused."""
    import h5py
    import pytest
    import xarray as xr

    from shipsim.errors import ShipsimError

    coords = {"case": (("case",), np.asarray(["a", "b"], dtype=object), {"long_name": "case name"}),
              "t": (("t",), np.arange(2000) / 10.0, io.variable_attrs("slow_time")),
              "label": (("t",), np.asarray(["x"] * 2000), {})}
    data = {"big": (("case", "t"), np.ones((2, 2000), np.float32), {"units": "W"}),
            "small": (("case",), np.array([1, 2], np.int8), {}),
            "why": (("case", "t"), np.full((2, 2000), "no", dtype=object), {"units": "1"})}
    path = io.write_netcdf(tmp_path / "a.nc", coords, data, {"title": "test", "n": 3})
    assert path == tmp_path / "a.nc" and not list(tmp_path.glob(".*.tmp"))
    with h5py.File(path) as f:
        assert f["big"].compression == "gzip" and f["big"].shuffle and f["big"].dtype == np.float32
        assert f["t"].compression is None and f["small"].compression is None and f["small"].dtype == np.int8
        assert h5py.check_string_dtype(f["why"].dtype) and h5py.check_string_dtype(f["label"].dtype)
        assert f["why"].compression is None
    with io.open_result(path) as view:
        assert list(view.sizes.items()) == [("case", 2), ("t", 2000)]
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        ds = ds.load()
    assert list(ds["case"].values) == ["a", "b"] and set(ds["why"].values.ravel()) == {"no"}
    assert ds["t"].attrs["units"] == "s" and ds["big"].attrs["units"] == "W" and ds.attrs["title"] == "test"
    np.testing.assert_array_equal(ds["t"].values, np.arange(2000) / 10.0)
    with pytest.raises(ShipsimError, match="exists; pass --overwrite"):
        io.write_netcdf(path, coords, data)
    io.write_netcdf(path, {}, {"small": (("case",), np.array([7], np.int8), {})}, overwrite=True)
    assert io.read_result(path)["small"].values.tolist() == [7]
    with pytest.raises(ValueError, match="dimension case of size 3, but 2 elsewhere"):
        io.write_netcdf(tmp_path / "b.nc", coords, {"bad": (("case",), np.zeros(3), {})})
    assert not (tmp_path / "b.nc").exists() and not list(tmp_path.glob(".*.tmp"))
