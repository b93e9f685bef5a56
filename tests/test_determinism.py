"""Results do not depend on the BLAS or numba thread count (issue 21, section 1).

The motion synthesis summed its phasors with a complex BLAS product (zgemm), whose last bits depend on how many
threads OpenBLAS splits it over and which CPU kernel it picks. The tests here run at sizes where OpenBLAS does go
multi-threaded (19 rows x 3000 components x 2000 samples: far above its 65536 x 4 multiply-add threshold), in
subprocesses with 1 and 2 threads, and check the synthesis against an independent fixed-order sum.
"""

import hashlib
import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from shipsim.motion.synthesis import DOFS, MotionModel

_THREAD_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "NUMBA_NUM_THREADS", "MKL_NUM_THREADS")


def _model(n=3000, seed=1):
    rng = np.random.default_rng(seed)
    om = rng.uniform(0.3, 2.0, n)
    we = om * rng.uniform(0.5, 1.5, n)
    coef = (rng.standard_normal((6, n)) + 1j * rng.standard_normal((6, n))) * 0.1
    wave = rng.standard_normal(n) + 1j * rng.standard_normal(n)
    return MotionModel(om, np.zeros(n), we, coef, wave, np.ones(6), DOFS, 2.0)


def _run_in_subprocess(code, threads):
    """Run ``code`` in a fresh interpreter with every thread-count variable set to ``threads`` (the rest of the
    environment, OPENBLAS_CORETYPE included, unchanged); return its stdout."""
    env = dict(os.environ)
    for v in _THREAD_VARS:
        env[v] = str(threads)
    r = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], env=env, capture_output=True, text=True,
                       timeout=600, cwd=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    assert r.returncode == 0, r.stderr[-3000:]
    return r.stdout.strip().splitlines()[-1]


def test_synthesis_is_the_fixed_order_sum_of_its_phasors():
    # an independent numpy evaluation of the same sum, one component at a time in ascending order: a BLAS product
    # (blocked, split over threads, vectorised over the component index) does not give these bits
    m = _model()
    nt = 2000
    dt = 1.0 / 500.0
    t = np.arange(nt) * dt
    s = m.synthesize(t, with_elevation=True)
    we, c = m.omega_e, m.coef
    mat = np.concatenate([c, c * (1j * we), c * (-(we**2)), m.wave_coef[None, :]], axis=0)
    from shipsim.motion import synthesis

    chunk = synthesis._CHUNK_BYTES // (16 * we.size)  # the synthesis' chunks of samples (699 here)
    assert chunk < nt
    # the table from the kernels' own sine and cosine (within 2.2e-16 of numpy's: tests/test_waterline.py); this
    # test is of the sum's order
    from shipsim import _trig

    tr_, ti_ = _trig.phasor_table(np.ascontiguousarray(we), dt, chunk, np.empty((we.size, chunk)),
                                  np.empty((we.size, chunk)))
    table = tr_ + 1j * ti_
    assert np.max(np.abs(table - np.exp(1j * np.outer(we, np.arange(chunk) * dt)))) < 4e-16
    acc = np.zeros((mat.shape[0], nt))
    for s0 in range(0, nt, chunk):
        e0 = min(nt, s0 + chunk)
        m0 = mat * np.exp(1j * we * (t[0] + s0 * dt))[None, :]
        ar, ai, tr, ti = m0.real, m0.imag, table.real[:, : e0 - s0], table.imag[:, : e0 - s0]
        for n in range(we.size):
            acc[:, s0:e0] += ar[:, n:n + 1] * tr[n][None, :] - ai[:, n:n + 1] * ti[n][None, :]
    np.testing.assert_array_equal(s.displacement, acc[0:6])
    np.testing.assert_array_equal(s.velocity, acc[6:12])
    np.testing.assert_array_equal(s.acceleration, acc[12:18])
    np.testing.assert_array_equal(s.elevation, acc[18])
    # and it is the motion: the direct cosine sum agrees to rounding
    idx = np.array([0, 777, nt - 1])
    np.testing.assert_allclose(s.displacement[:, idx], m.evaluate_direct(t[idx]), rtol=0, atol=1e-11)


_SYNTH = """
    import hashlib, numpy as np, sys
    sys.path.insert(0, "tests")
    from test_determinism import _model
    m = _model()
    t = np.arange(2000) / 500.0
    s = m.synthesize(t, with_elevation=True)
    nonuni = m.synthesize(t * (1 + 1e-3 * np.sin(t)))  # the direct (non-uniform) branch
    h = hashlib.sha256()
    for a in (s.displacement, s.velocity, s.acceleration, s.elevation, nonuni.displacement):
        h.update(np.ascontiguousarray(a).tobytes())
    print(h.hexdigest())
"""


def test_motion_synthesis_bit_identical_with_1_and_2_threads():
    assert _run_in_subprocess(_SYNTH, 1) == _run_in_subprocess(_SYNTH, 2)


_RUN = """
    import hashlib, json, numpy as np
    from shipsim import config, scenario
    cfg = config.load("configs/default.yaml").override(
        {"duration_s": 2.0, "sea": {"spreading": "cos2s", "num_directions": 15}})
    res = scenario.run(cfg)
    out = {}
    for c in res.cases:
        for name in ("motion", "motion_rate", "echo", "doppler"):
            out[c.name + "." + name] = hashlib.sha256(np.ascontiguousarray(getattr(c, name)).tobytes()).hexdigest()
    print(json.dumps(out, sort_keys=True))
"""


def test_a_run_is_bit_identical_with_1_and_2_threads():
    # a default 2 s run, short-crested (3000 wave components): motion, rates, echoes and Doppler of every case
    one = json.loads(_run_in_subprocess(_RUN, 1))
    two = json.loads(_run_in_subprocess(_RUN, 2))
    assert one.keys() == two.keys() and len(one) >= 4
    assert one == two, sorted(k for k in one if one[k] != two[k])


def test_synthesis_beyond_the_vectorized_phase_range_uses_numpy():
    """A uniform grid whose phasor table would reach past PHASE_MAX (10 samples a million seconds apart) is
    tabulated by numpy's exp instead, and still agrees with the direct cosine sum to the rounding of phases of
    1e7 rad."""
    from shipsim import _trig

    m = _model(n=50)
    t = np.arange(10) * 1.0e6
    assert np.max(np.abs(m.omega_e)) * 9 * 1.0e6 > _trig.PHASE_MAX  # the branch it tests
    s = m.synthesize(t)
    np.testing.assert_allclose(s.displacement, m.evaluate_direct(t), rtol=0, atol=1e-7)


def test_clutter_displacement_is_a_fixed_order_sum():
    # the clutter's footprint-averaged surface displacement, formerly two complex BLAS products
    from shipsim.motion._kernels import real_matmul

    rng = np.random.default_rng(3)
    a = rng.standard_normal((700, 400)) + 1j * rng.standard_normal((700, 400))
    b = rng.standard_normal((400, 37)) + 1j * rng.standard_normal((400, 37))
    ref = np.zeros((700, 37))
    for n in range(400):
        ref += a.real[:, n:n + 1] * b.real[n][None, :] - a.imag[:, n:n + 1] * b.imag[n][None, :]
    np.testing.assert_array_equal(real_matmul(a, b), ref)
    np.testing.assert_allclose(real_matmul(a, b), (a @ b).real, rtol=0, atol=1e-10)


SWEEP = """\
name: det
base:
  duration_s: 0.5
  seed: 3
  sea: {spreading: cos2s, num_directions: 15}
  processing: {spectrogram_length: 64, spectrogram_hop: 16, spectrogram_nfft: 64}
grid:
  sea.heading_deg: [30, 120]
seeds: 1
seed: 5
products: [metrics, echo]
executor: serial
"""


def test_a_serial_sweep_and_a_two_worker_sweep_give_the_same_store(tmp_path):
    # 3000 wave components per member: the old BLAS product was threaded in the (unpinned) serial process and
    # single-threaded in the pinned workers
    pytest.importorskip("dask.distributed")
    pytest.importorskip("zarr")
    from shipsim.sweep import engine, spec, store

    f = tmp_path / "det.yaml"
    f.write_text(SWEEP)
    engine.run_sweep(spec.load(f), tmp_path / "serial.zarr", log=lambda s: None)
    engine.run_sweep(spec.load(f), tmp_path / "two.zarr", executor="local", workers=2, log=lambda s: None)
    a, b = store.open_dataset(tmp_path / "serial.zarr"), store.open_dataset(tmp_path / "two.zarr")
    assert bool(a["done"].all()) and bool(b["done"].all())
    for name in ("metrics", "echo_re", "echo_im", "checksum"):
        x, y = np.asarray(a[name].values), np.asarray(b[name].values)
        assert np.array_equal(x.view(np.uint8) if x.dtype.kind == "f" else x,
                              y.view(np.uint8) if y.dtype.kind == "f" else y), name


_BEM = """
    import hashlib, numpy as np
    from shipsim.motion.bem import solve
    from shipsim.ship.hull import box
    v, f = box((-12, -4, -1.5), (12, 4, 2.0))
    om, chi, tables, info = solve.compute_raos(v, f, omega=[0.5, 1.0], headings_deg=[0.0, 90.0], max_panel_size=0.8)
    h = hashlib.sha256()
    for t in tables:
        for d in sorted(t):
            h.update(np.ascontiguousarray(t[d]).tobytes())
    print(info["panels"], h.hexdigest())
"""


def test_a_bem_solve_is_bit_identical_with_1_and_2_threads():
    # 1158 panels: a dense LU large enough for OpenBLAS to thread; the solved table is cached and used by every
    # later run (before the solve was pinned, its hash differed between 1 and 2 threads)
    pytest.importorskip("capytaine")
    pytest.importorskip("threadpoolctl")
    one, two = _run_in_subprocess(_BEM, 1), _run_in_subprocess(_BEM, 2)
    assert one.split()[0] == "1158" and one == two
