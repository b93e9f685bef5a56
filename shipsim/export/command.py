"""``shipsim export RESULT.nc --sigmf``: the I/Q of a saved result file as SigMF recordings with their truth labels
(:mod:`shipsim.export.sigmf`; docs/datasets.md). Errors are one line (exit 2) before anything is written."""

from __future__ import annotations

import importlib.util
from pathlib import Path

from ..errors import ShipsimError


def main(args):
    """The ``shipsim export`` command (module docstring)."""
    from .. import io
    from ..cmdline import check_out as _check_out

    if importlib.util.find_spec("sigmf") is None:
        raise ShipsimError("shipsim export --sigmf: needs the sigmf package: pip install 'shipsim[sigmf]'")
    path = Path(args.result)
    products = None
    if args.iq is not None:
        products = [p.strip() for p in str(args.iq).split(",") if p.strip()]
        if not products:
            raise ShipsimError(f"--iq: must be compressed, raw or both (comma-separated), got {args.iq!r}")
    with io.open_result(path):  # a missing or unreadable file: one line
        pass
    out = _check_out(args.out if args.out is not None else path.parent / f"{path.stem}_sigmf")
    from . import sigmf

    files, products = sigmf.targets(path, out, products)  # every check of the export, before any folder is made
    for f in files:
        io.check_writable(f, args.overwrite)
    out.mkdir(parents=True, exist_ok=True)
    written = sigmf.export(path, out, products, overwrite=args.overwrite)
    note = "" if "raw" in products or args.iq is not None else "; the file holds no raw I/Q (outputs.raw_iq: false)"
    print(f"shipsim: {path.name}: {len(written) // 2} SigMF recordings ({', '.join(products)} I/Q and truth per "
          f"case{note}) in {out}")
    for f in written:
        print(f"  wrote {f}")
    return 0


def add_parser(sub):
    """The ``export`` sub-command's parser (called by :func:`shipsim.cli.build_parser`)."""
    p = sub.add_parser("export", help="a result file's I/Q and truth labels as SigMF recordings (docs/datasets.md; "
                                      "the sigmf extra)")
    p.add_argument("result", help="result file (.nc) written by shipsim run")
    p.add_argument("--sigmf", dest="format", action="store_const", const="sigmf",
                   help="SigMF recordings (.sigmf-data + .sigmf-meta, and a .sigmf-collection): the default format")
    p.add_argument("--format", dest="format", choices=["sigmf"], default="sigmf", help="output format (sigmf)")
    p.add_argument("--out", default=None, help="folder for the recordings (default: RESULT's folder/NAME_sigmf)")
    p.add_argument("--iq", default=None, help="compressed, raw or compressed,raw (default: every I/Q the file "
                                              "holds; raw needs a run with outputs.raw_iq: true)")
    p.add_argument("--overwrite", action="store_true", help="replace existing recordings")
    p.set_defaults(func=main)
    return p
