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
    np.testing.assert_array_equal(ds["echo_re"].values[0], c.echo.real)
    np.testing.assert_array_equal(ds["echo_im"].values[0], c.echo.imag)
    np.testing.assert_array_equal(ds["slow_time"].values, res.t)
    assert ds["echo_re"].attrs["units"] == "sqrt(W)"
    assert ds.attrs["seed"] == cfg["seed"]
