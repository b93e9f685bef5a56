"""What the sub-commands share (the output folder's checks, the warnings' one-line report): the command line's
helpers below :mod:`shipsim.cli` and the commands of other packages (``shipsim isar``, ``shipsim export``), so
that none of them imports the command-line module itself."""

import os
import sys
from pathlib import Path

from .errors import ShipsimError


def check_out(out):
    """The output folder: refuse one under a file, an existing non-folder, or one that cannot be written."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ShipsimError(f"--out {out}: exists and is not a folder")
    q = out
    while not q.exists():
        q = q.parent
    if not q.is_dir():
        raise ShipsimError(f"--out {out}: {q} is a file, not a folder")
    if not os.access(q, os.W_OK | os.X_OK):
        raise ShipsimError(f"--out {out}: {q} is not writable")
    return out


def check_space(out, nbytes):
    """Refuse a run whose result file would not fit on the output folder's file system."""
    import shutil

    q = Path(out)
    while not q.exists():
        q = q.parent
    free = shutil.disk_usage(q).free
    if nbytes > free:
        raise ShipsimError(f"--out {out}: the result needs up to {nbytes / 2**30:.1f} GiB, only "
                           f"{free / 2**30:.1f} GiB free")


def show_warnings(caught):
    """Print each warning once, on one line; returns the texts shown."""
    seen = []
    for w in caught:
        text = " ".join(str(w.message).split())
        if text not in seen:
            seen.append(text)
            print(f"shipsim: warning: {text}", file=sys.stderr)
    return seen
