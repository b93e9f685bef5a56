"""Running a sweep: members on an executor, each writing its own region of the store.

Executors (none home-made): ``serial`` (this process), ``local`` (a ``dask.distributed.LocalCluster`` of worker
processes with one thread each and numba/BLAS threads pinned to 1, so W workers use W cores), and a Dask scheduler
address (``--scheduler tcp://host:port``; its workers must import this shipsim and reach the store's path).

Before any work: the store target is checked (refused if it exists without --resume/--overwrite), the size of the
store is estimated from its template and the run time from one member run here (the first pending one, whose result
is kept); past ``limits`` (store_gib, hours) the sweep is refused unless ``allow_large``. A member that raises is
recorded in the store (its config and the one-line error), reported on the progress bar, and listed in the
summary; the others go on. ``--resume`` runs the members that are not done (pending or failed).
"""

from __future__ import annotations

import json
import math
import os
import platform
import sys
import time
import warnings

import numpy as np

from ..errors import ShipsimError
from . import store as _store

#: environment of the local executor's worker processes: one compute thread each
PINNED_ENV = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
              "MKL_NUM_THREADS": "1", "VECLIB_MAXIMUM_THREADS": "1", "NUMEXPR_NUM_THREADS": "1"}

_SOFTWARE = {}


def software():
    """Versions a member runs with (JSON string; computed once per process)."""
    if not _SOFTWARE:
        import numba
        import scipy

        from .. import __version__

        _SOFTWARE["json"] = json.dumps({"shipsim": __version__, "numpy": np.__version__, "scipy": scipy.__version__,
                                        "numba": numba.__version__, "python": platform.python_version()},
                                       sort_keys=True)
    return _SOFTWARE["json"]


def _dirichlet(omega, npts, dt):
    """|mean over npts samples of exp(j omega m dt)| [1] (1 at omega = 0)."""
    x = 0.5 * omega * dt
    num = np.sin(npts * x)
    den = npts * np.sin(x)
    out = np.ones_like(omega, dtype=float)
    ok = np.abs(den) > 1e-300
    out[ok] = np.abs(num[ok] / den[ok])
    return out


def mean_square_variance(coef, omega_e, npts, dt):
    """Variance over the random phases of the record mean square of ``x(t) = sum a_n cos(w_n t + phi_n)`` sampled at
    ``npts`` points ``dt`` apart, given amplitudes ``|coef|`` and encounter frequencies ``omega_e`` [rad/s]. Its
    expectation is ``sum a_n^2 / 2``, the model variance; this is the spread of one record's estimate around it.
    """
    a2 = np.abs(np.asarray(coef)) ** 2
    w = np.asarray(omega_e, dtype=float)
    keep = a2 > 0
    a2, w = a2[keep], w[keep]
    if a2.size == 0:
        return 0.0
    if a2.size > 4000:
        return float("nan")
    own = np.sum((a2 / 2) ** 2 * _dirichlet(2 * w, npts, dt) ** 2 / 2)
    pair = np.outer(a2, a2) * (_dirichlet(w[:, None] - w[None, :], npts, dt) ** 2
                               + _dirichlet(w[:, None] + w[None, :], npts, dt) ** 2) / 2
    iu = np.triu_indices(a2.size, 1)
    return float(own + pair[iu].sum())


def member_values(res, sg_cases, products, nbins=None):
    """The store values of one member's :class:`shipsim.pipeline.run.RunResult`."""
    from ..choices import DOFS

    model = res.model
    dt = 1.0 / res.radar.prf
    P = res.t.size
    rows = []
    for c in res.cases:
        m = dict(c.metrics)
        for d in ("roll", "pitch"):
            j = DOFS.index(d)
            m[f"msq_{d}"] = float(np.mean(np.asarray(c.motion[j], dtype=float) ** 2))
            on = d in c.dofs
            m[f"var_model_{d}"] = float(model.variance[j]) if on else 0.0
            m[f"msq_var_model_{d}"] = mean_square_variance(model.coef[j], model.omega_e, P, dt) if on else 0.0
        m["snr_reference_db"] = res.info["snr_reference_db"]
        rows.append([float(m.get(k, np.nan)) for k in _store.METRICS])
    out = {"metrics": np.asarray(rows)}
    if "spectrogram" in products:
        out["spectrogram"] = np.stack([c.spectrogram.power for c in res.cases if c.name in sg_cases]).astype(
            np.float32)
    if "isar" in products:  # the case's one ISAR image and its labels (shipsim.isar.product)
        out["isar_image"] = np.stack([c.isar["image"][0] for c in res.cases]).astype(np.float32)
        lab = []
        for c in res.cases:
            o = c.isar
            v = {k: float(np.asarray(o[k])[0]) for k in _store.ISAR_LABELS if k in o}
            v.update(normal_x=float(o["normal"][0, 0]), normal_y=float(o["normal"][0, 1]),
                     normal_z=float(o["normal"][0, 2]), cross_range_scale=res.radar.wavelength
                     / (2 * float(o["omega_eff_truth"][0])) if o["omega_eff_truth"][0] > 0 else np.nan)
            lab.append([v[k] for k in _store.ISAR_LABELS])
        out["isar_truth"] = np.asarray(lab)
    if "echo" in products:  # padded with NaN to the store's range bins (the most any grid point's window has)
        member_bins = res.ranges.size
        pad = (nbins or member_bins) - member_bins
        e = np.stack([c.echo for c in res.cases])
        out["echo_re"] = np.pad(e.real.astype(np.float32), ((0, 0), (0, 0), (0, pad)), constant_values=np.nan)
        out["echo_im"] = np.pad(e.imag.astype(np.float32), ((0, 0), (0, 0), (0, pad)), constant_values=np.nan)
        out["range_m"] = np.pad(res.ranges, (0, pad), constant_values=np.nan)
    return out


def _one_line(e):
    text = " ".join(str(e).split())
    return f"{type(e).__name__}: {text}" if text else type(e).__name__


def compute_member(cfg_dict, sg_cases, products, nbins=None):
    """Run one member's scenario (the mapping :meth:`shipsim.sweep.spec.Sweep.member_dict` gives), from its plan
    (:func:`shipsim.sweep.spec.member_plan`). Returns (values, config_json): config_json the plan's provenance
    (the member's resolved scenario)."""
    from ..pipeline.run import execute
    from .spec import member_plan

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # aliasing and notices are per-run messages; the metrics keep max_abs_hz
        plan = member_plan(cfg_dict)
        res = execute(plan)
    return member_values(res, sg_cases, products, nbins), plan.provenance


def run_member(store_path, index, cfg_dict, sg_cases, products, nbins=None, pin=False):
    """Run one member and write its region of the store (on whichever process runs it). Never raises for a member
    failure: the error is stored with the member's config. Returns a small summary dict."""
    t0 = time.perf_counter()
    if pin:
        try:
            import numba

            numba.set_num_threads(1)
        except Exception:  # noqa: BLE001 - pinning is best effort
            pass
    cfg_json = json.dumps(cfg_dict, sort_keys=True, default=str)
    try:
        values, cfg_json = compute_member(cfg_dict, sg_cases, products, nbins)
        values["error"] = ""
        values["done"] = True
        err = ""
    except Exception as e:  # noqa: BLE001 - any member failure is recorded, never raised
        err = _one_line(e)
        values = {"error": err, "done": False}
    values.update(config_json=cfg_json, software=software(), wall_s=time.perf_counter() - t0)
    _store.write_member(store_path, index, values)
    return {"index": tuple(index), "error": err, "wall_s": values["wall_s"]}


def resolve_executor(sw, executor=None, workers=None, scheduler=None):
    """(kind, workers, scheduler address): kind 'serial', 'local' or 'scheduler'."""
    from .spec import check_scheduler

    sched = scheduler or sw.scheduler
    if sched:
        check_scheduler("--scheduler", sched)
        if executor == "serial":
            raise ShipsimError("--scheduler: given with --executor serial; drop one")
        return "scheduler", workers, sched
    ex = executor or sw.executor
    n = workers or sw.workers or os.cpu_count() or 1
    if ex == "auto":
        ex = "local" if n > 1 else "serial"
    if ex == "serial":
        n = 1
    return ex, n, None


class _Progress:
    def __init__(self, total, enabled, label):
        self.bar = None
        self.failed = 0
        if enabled:
            from tqdm import tqdm

            self.bar = tqdm(total=total, desc=label, unit="member", file=sys.stderr, dynamic_ncols=True)

    def update(self, label, err):
        if err:
            self.failed += 1
            self.say(f"shipsim: member {label} failed: {err}")
        if self.bar is not None:
            if self.failed:
                self.bar.set_postfix_str(f"{self.failed} failed")
            self.bar.update(1)

    def say(self, text):
        if self.bar is not None:
            self.bar.write(text, file=sys.stderr)
        else:
            print(text, file=sys.stderr)

    def close(self):
        if self.bar is not None:
            self.bar.close()


def run_sweep(sw, path, *, executor=None, workers=None, scheduler=None, resume=False, overwrite=False,
              allow_large=False, progress=False, log=print, cluster_kwargs=None):
    """Run (or resume) a sweep into the store at ``path``. Returns the summary dict: ``members``, ``ran``,
    ``done``, ``failed`` (list of (label, config overrides, error)), ``wall_s``, ``executor``, ``workers``,
    ``estimate`` (store bytes, seconds)."""
    t_start = time.perf_counter()
    kind, nworkers, sched = resolve_executor(sw, executor, workers, scheduler)
    action = _store.check_target(path, overwrite, resume)
    client = connect(sched) if kind == "scheduler" else None  # before anything is written or run
    try:
        return _run_sweep(sw, path, t_start, kind, nworkers, sched, client, action, allow_large, progress, log,
                          cluster_kwargs)
    finally:
        if client is not None:
            client.close()


#: seconds to wait for a Dask scheduler to answer before refusing the sweep
CONNECT_TIMEOUT_S = 10


def connect(sched, timeout_s=None):
    """A ``dask.distributed.Client`` of the scheduler at ``sched``, connected within ``timeout_s`` [s]; a
    ShipsimError naming ``--scheduler`` when it does not answer (nothing has been written yet)."""
    import logging

    from dask.distributed import Client

    timeout_s = CONNECT_TIMEOUT_S if timeout_s is None else timeout_s
    log = logging.getLogger("distributed")
    level = log.level
    log.setLevel(logging.CRITICAL)  # its retries are not the user's business: the one-line error below says it all
    try:
        return Client(sched, timeout=f"{timeout_s}s")
    except Exception as e:  # noqa: BLE001 - OSError, TimeoutError, ValueError of a bad address: one line
        raise ShipsimError(f"--scheduler: cannot connect to {sched} within {timeout_s} s "
                           f"({_one_line(e)[:200]})") from None
    finally:
        log.setLevel(level)


def _run_sweep(sw, path, t_start, kind, nworkers, sched, client, action, allow_large, progress, log,
               cluster_kwargs):
    nbins = _store.echo_bins(sw) if "echo" in sw.products else None
    ds, enc = _store.template(sw, nbins)
    if action == "resume":
        _store.check_identity(sw, path)
        done, damaged = _store.verify(path)
        if damaged:
            flat = [int(np.ravel_multi_index(i, sw.shape)) for i in damaged]
            log(f"shipsim: {sw.name}: {len(damaged)} member(s) marked done do not verify against their checksum "
                f"(damaged store), running them again: {', '.join(sw.label(f) for f in flat[:5])}"
                f"{' ...' if len(flat) > 5 else ''}")
        pending = [int(f) for f in np.flatnonzero(~done.ravel())]
    else:
        pending = list(range(sw.num_members))
    total_bytes = _store.nbytes(ds)
    pend_bytes = total_bytes * len(pending) // max(1, sw.num_members)
    import shutil
    from pathlib import Path

    q = Path(path)
    while not q.exists():
        q = q.parent
    free = shutil.disk_usage(q).free
    gib = total_bytes / 2**30
    if pend_bytes > free:
        raise ShipsimError(f"{path}: the store needs up to {pend_bytes / 2**30:.2f} GiB (uncompressed), only "
                           f"{free / 2**30:.2f} GiB free")
    if gib > sw.limits["store_gib"] and not allow_large:
        raise ShipsimError(f"{path}: the store would hold up to {gib:.2f} GiB (uncompressed), above limits.store_gib "
                           f"= {sw.limits['store_gib']:g}; raise the limit or pass --allow-large")
    summary = {"members": sw.num_members, "ran": len(pending), "failed": [], "executor": kind,
               "workers": nworkers, "store": str(path), "store_bytes_estimate": total_bytes}
    if not pending:
        log(f"shipsim: {sw.name}: all {sw.num_members} members are done already")
        summary.update(done=sw.num_members, wall_s=time.perf_counter() - t_start, estimate_s=0.0)
        return summary
    # the first pending member runs here before anything is written: its time gives the estimate
    first = pending[0]
    t0 = time.perf_counter()
    cfg0 = sw.member_dict(first)
    try:
        vals0, cfg0_json = compute_member(cfg0, sw.spectrogram_cases, sw.products, nbins)
        vals0.update(error="", done=True)
    except Exception as e:  # noqa: BLE001 - recorded like any member failure
        vals0 = {"error": _one_line(e), "done": False}
        cfg0_json = json.dumps(cfg0, sort_keys=True, default=str)
    t_member = time.perf_counter() - t0
    vals0.update(config_json=cfg0_json, software=software(), wall_s=t_member)
    par = nworkers if kind != "scheduler" else max(1, nworkers or 1)
    est = t_member * (len(pending) - 1) / max(1, par)
    summary["estimate_s"] = est
    log(f"shipsim: {sw.name}: {sw.num_members} members ({' x '.join(map(str, sw.shape))}), {len(pending)} to run; "
        f"store up to {gib:.2f} GiB uncompressed; one member {t_member:.2f} s, so about {_hms(est)} on "
        f"{'the scheduler ' + sched if kind == 'scheduler' else f'{par} {kind} worker' + ('s' if par > 1 else '')}"
        f"{' (per worker there)' if kind == 'scheduler' and not nworkers else ''}")
    if est / 3600 > sw.limits["hours"] and not allow_large:
        raise ShipsimError(f"{sw.name}: estimated {_hms(est)}, above limits.hours = {sw.limits['hours']:g}; raise "
                           "the limit, run fewer members, or pass --allow-large")
    if action != "resume":
        _store.create(sw, path, ds, enc, replace=action == "replace")
    bar = _Progress(len(pending), progress, sw.name)
    try:
        _store.write_member(path, sw.index(first), vals0)
        bar.update(sw.label(first), vals0["error"])
        if vals0["error"]:
            summary["failed"].append((sw.label(first), sw.member_overrides(first), vals0["error"]))
        rest = pending[1:]
        if kind == "serial":
            _run_serial(sw, path, rest, nbins, bar, summary)
        else:
            _run_dask(sw, path, rest, nbins, bar, summary, kind, nworkers, sched, cluster_kwargs or {}, client)
    finally:
        bar.close()
    done, _ = _store.status(path)
    summary["done"] = int(done.sum())
    summary["wall_s"] = time.perf_counter() - t_start
    return summary


def _hms(s):
    if not math.isfinite(s):
        return "?"
    if s < 120:
        return f"{s:.0f} s"
    if s < 7200:
        return f"{s / 60:.1f} min"
    return f"{s / 3600:.1f} h"


def _args(sw, flat, path, nbins, pin):
    return (str(path), sw.index(flat), sw.member_dict(flat), list(sw.spectrogram_cases), list(sw.products), nbins, pin)


def _record(sw, flat, r, bar, summary):
    bar.update(sw.label(flat), r["error"])
    if r["error"]:
        summary["failed"].append((sw.label(flat), sw.member_overrides(flat), r["error"]))


def _run_serial(sw, path, members, nbins, bar, summary):
    for flat in members:
        _record(sw, flat, run_member(*_args(sw, flat, path, nbins, False)), bar, summary)


def _run_dask(sw, path, members, nbins, bar, summary, kind, nworkers, sched, cluster_kwargs, client=None):
    import logging

    from dask.distributed import Client, LocalCluster, as_completed

    cluster = None
    if kind == "local":
        kw = dict(n_workers=nworkers, threads_per_worker=1, processes=True, dashboard_address=None,
                  silence_logs=logging.ERROR, env=dict(PINNED_ENV))
        kw.update(cluster_kwargs)
        import dask

        # Dask's nanny sets MALLOC_TRIM_THRESHOLD_ in its workers, which switches off glibc's dynamic mmap threshold:
        # every large numpy temporary of a member is then mmap'd, page-faulted and unmapped again (measured: a
        # worker spent a third of its time in the kernel, a member cost 40 % more than in one process). Left out,
        # the workers allocate as the serial run does.
        environ = {k: v for k, v in (dask.config.get("distributed.nanny.pre-spawn-environ", None) or {}).items()
                   if k != "MALLOC_TRIM_THRESHOLD_"}
        with dask.config.set({"distributed.nanny.pre-spawn-environ": environ}):
            cluster = LocalCluster(**kw)
        client = Client(cluster)
    elif client is None:
        client = connect(sched)
    try:
        nthreads = sum(client.nthreads().values()) or 1
        window = 2 * nthreads + 2  # bounded in flight: memory and the scheduler stay small for any sweep size
        queue = list(members)[::-1]
        futures = {}
        ac = as_completed()

        def submit():
            flat = queue.pop()
            f = client.submit(run_member, *_args(sw, flat, path, nbins, True), key=f"shipsim-member-{flat}",
                              pure=False, retries=0)
            futures[f.key] = flat
            ac.add(f)

        for _ in range(min(window, len(queue))):
            submit()
        for f in ac:
            flat = futures.pop(f.key)
            try:
                r = f.result()
            except Exception as e:  # noqa: BLE001 - a worker that died: recorded by the parent
                err = f"worker lost: {_one_line(e)}"
                _store.write_member(path, sw.index(flat), {"error": err, "done": False,
                                                          "config_json": sw.member_provenance(flat),
                                                          "software": software()})
                r = {"error": err}
            _record(sw, flat, r, bar, summary)
            f.release()
            if queue:
                submit()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
