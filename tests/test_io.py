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
