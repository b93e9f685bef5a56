"""``shipsim isar SCENARIO|RESULT``: ISAR images of a scenario (a run with ``isar.enabled``), or of a saved result
file that holds the compressed echoes (its stored scenario rebuilt by the build stage, its motion and echoes read
from the file). Writes the result file (from a scenario) or ``NAME_isar.nc`` (from a result), and the ISAR figures
(:mod:`shipsim.isar.plots`), into ``--out``; errors are one line (exit 2) before any work.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from ..errors import ShipsimError

#: command-line options -> isar keys
OPTIONS = ("selection", "range_alignment", "autofocus", "formation", "window_s")


def _isar_overrides(args):
    over = {}
    for k in OPTIONS:
        v = getattr(args, k, None)
        if v is not None:
            over[k] = v
    return over


def write_isar_file(path, coords, data, attrs, case_names, scatterers, overwrite=False):
    """Write the ISAR arrays (:func:`shipsim.isar.product.result_arrays`: ``coords`` name -> values, ``data`` name
    -> array) to a NetCDF-4 file at ``path``, atomically (:func:`shipsim.io.write_netcdf`: never over an existing
    file unless ``overwrite``), with the ``case`` coordinate (``case_names``), the ``xyz`` labels and the
    ``scatterer`` indices (0 .. ``scatterers`` - 1), units and long names from :data:`shipsim.io.VARIABLES`, and the
    global attributes ``attrs``. Returns the path."""
    from ..io import VARIABLES, variable_attrs, write_netcdf

    axes = {"case": np.asarray(case_names, dtype=object), "xyz": np.asarray(["x", "y", "z"], dtype=object),
            "scatterer": np.arange(scatterers), **coords}
    coordinates = {name: ((name,), values, variable_attrs(name)) for name, values in axes.items()}
    arrays = {name: (VARIABLES[name][0], values, variable_attrs(name)) for name, values in data.items()}
    return write_netcdf(path, coordinates, arrays, attrs, overwrite)


def from_scenario(args, cfg, out):
    """A run of the scenario with ISAR on, streamed to ``out/NAME.nc``; returns (plan, the cases' ISAR products,
    the result file, the run's :class:`~shipsim.pipeline.run.RunResult`)."""
    from .. import io
    from ..pipeline import build
    from ..pipeline.run import run

    plan = build.plan(build.with_isar(cfg, _isar_overrides(args)), to_file=True)
    path = out / f"{plan.name}.nc"
    io.check_writable(path, args.overwrite)
    out.mkdir(parents=True, exist_ok=True)
    with io.ResultWriter(path, overwrite=args.overwrite) as sink:
        res = run(None, plan=plan, sink=sink)
    return plan, [c.isar for c in res.cases], path, res


def main(args):
    """The ``shipsim isar`` command (module docstring)."""
    import warnings

    from .. import config
    from ..cmdline import check_out as _check_out
    from ..cmdline import show_warnings as _show_warnings
    from ..resources import scenario_path
    from .plots import isar_figures
    from .product import result_arrays
    from .truth import omega_eff_samples

    src = Path(args.source)
    out = _check_out(args.out)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        if src.suffix == ".nc":
            plan, products, omega_t, written = from_result(args, src, out)
        else:
            cfg = config.load(scenario_path(args.source))
            plan, products, written, res = from_scenario(args, cfg, out)
            omega_t = [omega_eff_samples(plan, c.motion, c.motion_rate) for c in res.cases]
        coords, data = result_arrays(products, plan.radar.wavelength)
        figs = isar_figures(data, coords, plan.case_names, plan.name, out, args.overwrite, omega_t)
    _show_warnings(caught)
    for c, name in enumerate(plan.case_names):
        for w in range(data["isar_start"].shape[1]):
            if not np.isfinite(data["isar_start"][c, w]):
                continue
            from .truth import VIEW_TYPES

            print(f"  case {name:<8} window {data['isar_start'][c, w]:6.2f} s + {data['isar_length'][c, w]:.2f} s  "
                  f"{VIEW_TYPES[int(data['isar_view'][c, w])]:<7} |Omega_eff| {data['isar_omega_eff_truth'][c, w]:.4f}"
                  f" rad/s (data {data['isar_omega_eff_data'][c, w]:.4f})  contrast "
                  f"{data['isar_contrast_unfocused'][c, w]:.1f} -> {data['isar_contrast'][c, w]:.1f}")
            if data["isar_omega_eff_data_reason"][c, w]:
                print(f"    no |Omega_eff| from the data: {data['isar_omega_eff_data_reason'][c, w]}")
    for f in [written, *figs.values()]:
        print(f"  wrote {f}")
    return 0


def from_result(args, path, out):
    """ISAR of a saved result file: (plan, products, omega_t, written file)."""
    from .. import config, io
    from ..motion.synthesis import MotionSeries
    from ..pipeline import build
    from .product import isar_case
    from .truth import omega_eff_samples

    with io.open_result(path) as view:
        if "resolved_config_json" not in view.attrs:
            raise ShipsimError(f"{path}: not a shipsim result file (no resolved_config_json attribute)")
        if "echo_re" not in view:
            raise ShipsimError(f"{path}: holds no compressed echoes (echo_re, echo_im) to image")
        resolved = json.loads(view.attrs["resolved_config_json"])
        plan = build.plan(build.with_isar(config.validate(resolved), _isar_overrides(args)))
        num_pulses, num_bins = view.sizes["slow_time"], view.sizes["range"]
        if (num_pulses, num_bins) != (plan.num_pulses, plan.window.num_bins):
            raise ShipsimError(f"{path}: its echoes are {num_pulses} pulses x {num_bins} bins, but its scenario "
                               f"now plans {plan.num_pulses} x {plan.window.num_bins} (a different shipsim version?)")
        gate = view["range_gate_offset"].values
        range0 = float(view["range"].values[0])
        mocomp = bool(int(view.attrs.get("motion_compensated", 0)))
        products, omega_t = [], []
        for c, case in enumerate(plan.cases):
            echo = view["echo_re"][c].values.astype(float) + 1j * view["echo_im"][c].values.astype(float)
            disp, vel = view["motion"][c].values, view["motion_rate"][c].values
            series = MotionSeries(plan.t, disp, vel, np.zeros_like(disp), tuple(case.dofs))
            products.append(isar_case(plan.isar, echo, plan.t, plan.radar.prf, plan.radar.wavelength,
                                      plan.window.spacing, range0, gate, plan.reference.two_way_length, mocomp,
                                      plan.track, series, plan.scatterers.positions, plan.radar.position))
            omega_t.append(omega_eff_samples(plan, disp, vel))
    from .product import result_arrays

    coords, data = result_arrays(products, plan.radar.wavelength)
    attrs = {"title": f"shipsim ISAR of {plan.name}", "source_file": path.name,
             "resolved_config_json": plan.provenance, "carrier_hz": plan.radar.carrier,
             "bandwidth_hz": plan.radar.bandwidth, "prf_hz": plan.radar.prf}
    target = out / f"{plan.name}_isar.nc"
    if target.resolve() == path.resolve():
        raise ShipsimError(f"--out {out}: {target.name} would replace the source file")
    written = write_isar_file(target, coords, data, attrs, plan.case_names, len(plan.scatterers), args.overwrite)
    return plan, products, omega_t, written


def add_parser(sub):
    """The ``isar`` sub-command's parser (called by :func:`shipsim.cli.build_parser`)."""
    from ..choices import ISAR_ALIGNMENTS, ISAR_AUTOFOCUS, ISAR_FORMATIONS, ISAR_SELECTIONS

    p = sub.add_parser("isar", help="ISAR images of a scenario, or of a saved result file with compressed echoes "
                                    "(docs/isar.md)")
    p.add_argument("source", help="a scenario (YAML file or packaged example) or a result file (.nc)")
    p.add_argument("--out", default="results", help="output folder (default: results)")
    p.add_argument("--overwrite", action="store_true", help="replace existing files")
    p.add_argument("--selection", choices=ISAR_SELECTIONS, default=None, help="override isar.selection")
    p.add_argument("--range-alignment", dest="range_alignment", choices=ISAR_ALIGNMENTS, default=None,
                   help="override isar.range_alignment")
    p.add_argument("--autofocus", choices=ISAR_AUTOFOCUS, default=None, help="override isar.autofocus")
    p.add_argument("--formation", choices=ISAR_FORMATIONS, default=None, help="override isar.formation")
    p.add_argument("--window-s", dest="window_s", type=float, default=None, help="override isar.window_s")
    p.set_defaults(func=main)
    return p


if __name__ == "__main__":  # pragma: no cover
    sys.exit("run it as: shipsim isar SCENARIO|RESULT")
