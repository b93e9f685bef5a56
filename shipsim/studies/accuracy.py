"""Run time against error (``shipsim bench accuracy``).

One scenario (configs/paper_sea_state_4.yaml: LCU 1610, 100 scattering points, 10 s at 500 Hz, all DOFs, flat sea
reflecting, noise off so that differences are the methods' own) through each method, each in its own process so
that its peak memory (RSS) is its own. Errors are against a reference, Sionna RT traced on every pulse with
float64 path lengths: the default (``sionna.sea_paths: analytic``, deterministic flat-sea paths), or for the rows
marked "sea paths traced" the same with Sionna's sampled sea paths (the earlier default), so that each row's error
is its re-use error, not the difference between the two sea models (one row gives that difference itself):

* spectrogram error: 10 log10(||S - S_ref||^2 / ||S_ref||^2) of the power spectrograms [dB]
* echo error: the same for the complex range-compressed echoes [dB]
* max phase error: max of |arg(e / e_ref)| over the echo samples (pulse, range bin) within 20 dB of the peak [rad]
* ridge error: max over frames of |ridge - ridge_ref| (strongest Doppler bin) [Hz]
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from shipsim.resources import example_path


TRACED = {"sea_paths": "traced"}
#: (name, options, index of the row it is compared with)
METHODS = [("reference: Sionna every pulse, float64 lengths", {"backend": "sionna", "retrace": "every"}, 0),
           ("reference, sea paths traced: Sionna every pulse, float64 lengths",
            {"backend": "sionna", "retrace": "every", **TRACED}, 1),
           ("Sionna every pulse, sea paths traced, vs the analytic-sea reference",
            {"backend": "sionna", "retrace": "every", **TRACED}, 0),
           ("Sionna every pulse, raw float32 tau, sea paths traced",
            {"backend": "sionna", "retrace": "every", "length_mode": "float32", **TRACED}, 1)]
METHODS += [(f"Sionna re-traced every {k} pulses", {"backend": "sionna", "retrace": "fixed", "retrace_every": k}, 0)
            for k in (2, 5, 10, 25, 50, 100)]
METHODS += [("Sionna adaptive (default)", {"backend": "sionna", "retrace": "adaptive"}, 0),
            ("Sionna adaptive, sea paths traced (the earlier default)",
             {"backend": "sionna", "retrace": "adaptive", **TRACED}, 1),
            ("analytic image method", {"backend": "image_method"}, 0),
            ("free-space point scatterers (no sea)", {"backend": "free_space"}, 0)]


def _config(opts, duration):
    from shipsim import config

    cfg = config.load(example_path("paper_sea_state_4"))
    return cfg.override({"duration_s": duration, "cases": [{"name": "all", "dofs": ["heave", "roll", "pitch", "yaw"]}],
                         "radar.noise": False, "outputs": {"figures": False, "range_doppler": False},
                         "backend": opts["backend"], "sea.reflect": opts["backend"] != "free_space",
                         "sionna": {k: opts[k] for k in ("retrace", "retrace_every", "length_mode", "sea_paths")
                                    if k in opts}})


def worker(opts_json, out_path, duration):
    """Run one method; save echo, spectrogram, timings and peak RSS."""
    from shipsim import scenario

    opts = json.loads(opts_json)
    cfg = _config(opts, float(duration))
    t0 = time.perf_counter()
    res = scenario.run(cfg)
    wall = time.perf_counter() - t0
    c = res.cases[0]
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    np.savez(out_path, echo=c.echo, sg=c.spectrogram.power, doppler=c.spectrogram.doppler, wall=wall,
             rss=rss, traced=res.info.get("traced", -1), paths_s=res.info["timing_s"]["paths"])


def bench_accuracy(args):
    duration = 0.4 if getattr(args, "quick", False) else 10.0  # quick: a smoke run of every method (tests)
    tmp = Path(tempfile.mkdtemp(prefix="shipsim_acc_"))
    from shipsim.studies.progress import steps

    done = {}
    bar = steps(len(METHODS), "bench accuracy (methods)")
    try:
        _run_methods(tmp, duration, done, bar)
    finally:
        bar.close()
    return summarize(tmp, duration, getattr(args, "out", None))


def _run_methods(tmp, duration, done, bar):
    for i, (name, opts, _) in enumerate(METHODS):
        f = tmp / f"m{i}.npz"
        key = json.dumps(opts, sort_keys=True)
        if key in done:  # the same run compared with another reference
            f.write_bytes(done[key].read_bytes())
            bar.update()
            continue
        done[key] = f
        r = subprocess.run([sys.executable, "-m", "shipsim.studies.accuracy", json.dumps(opts), str(f), str(duration)],
                           capture_output=True, text=True, env=dict(os.environ))
        if r.returncode != 0:
            raise RuntimeError(f"accuracy worker {name!r} failed: {r.stderr[-2000:]}")
        print(f"  {name}: {float(np.load(f)['wall']):.2f} s", file=sys.stderr)
        bar.update()


def summarize(folder, duration, out=None):
    """Table rows (and the plot next to ``out``) from the workers' files in ``folder``."""
    folder = Path(folder)
    data = {name: dict(np.load(folder / f"m{i}.npz")) for i, (name, _, _) in enumerate(METHODS)}
    fs_time = float(data[METHODS[-1][0]]["wall"])
    rows, plot = [], []
    for name, _, r in METHODS:
        d, ref = data[name], data[METHODS[r][0]]
        strong = np.abs(ref["echo"]) > 0.1 * np.abs(ref["echo"]).max()  # bins within 20 dB of the peak
        rr = ref["doppler"][np.argmax(ref["sg"], 0)]
        e_sg = 10 * np.log10(max(np.sum((d["sg"] - ref["sg"]) ** 2) / np.sum(ref["sg"] ** 2), 1e-30))
        e_echo = 10 * np.log10(max(np.sum(np.abs(d["echo"] - ref["echo"]) ** 2) / np.sum(np.abs(ref["echo"]) ** 2),
                                   1e-30))
        ph = np.abs(np.angle(d["echo"][strong] / ref["echo"][strong]))
        ridge = np.abs(d["doppler"][np.argmax(d["sg"], 0)] - rr)
        wall = float(d["wall"])
        tr = int(d["traced"])
        rows.append((name, f"{duration:g} s, {int(duration * 500)} pulses, 100 points"
                     + (f", {tr} traces" if tr >= 0 else ""), wall,
                     f"spectrogram {e_sg:.1f} dB, echo {e_echo:.1f} dB, phase max {ph.max():.2e} / 99 % "
                     f"{np.percentile(ph, 99):.1e} rad, ridge max {ridge.max():.2f} / median {np.median(ridge):.2f} Hz,"
                     f" {wall / fs_time:.1f}x free space, peak RSS {float(d['rss']) / 2**30:.2f} GiB"))
        if METHODS[r][0] != name:  # the references themselves have no error
            plot.append((name, wall, e_sg))
    if out:
        _plot(plot, float(data[METHODS[0][0]]["wall"]), Path(out).parent / "figures" / "accuracy.png")
    return rows


def _plot(points, ref_time, path):
    from shipsim.plotting import pyplot, save_figure

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 4.5), constrained_layout=True)
    for k, (name, t, e) in enumerate(points):
        ax.plot(t, e, "o")
        ax.annotate(name.replace("Sionna ", ""), (t, e), fontsize=6, xytext=(5, -9 if k % 2 else 4),
                    textcoords="offset points")
    ax.axvline(ref_time, color="k", ls="--", lw=0.8)
    ax.annotate(f"reference ({ref_time:.0f} s)", (ref_time, -5), fontsize=6, rotation=90,
                xytext=(-9, 0), textcoords="offset points", va="top")
    ax.set_xscale("log")
    ax.set_xlabel("run time [s] (log)")
    ax.set_ylabel("spectrogram error vs every-pulse tracing [dB]")
    ax.axhline(-40, color="r", ls=":", lw=0.8)
    ax.set_title("run time against error, paper sea state 4 scenario", fontsize=9)
    save_figure(fig, path, overwrite=True)


if __name__ == "__main__":
    worker(sys.argv[1], sys.argv[2], sys.argv[3])
