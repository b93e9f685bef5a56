"""On-disk cache of the compressed-pulse response table (:attr:`shipsim.radar.waveform.LFMPulse.response_table`),
as numba caches its kernels: computing the table costs about 0.06 s of every run (the matched filter of 256
fractional delays), reading it back about 1 ms.

* **Key**: every field of the pulse (``repr`` of each value, so 1e8 and 100000000.0 agree and 1e8 and 1.0000001e8
  do not), the code that computes the table (the bytes of ``waveform.py`` and ``dsp.py``), numpy's version (its
  FFT) and shipsim's; a change to any of them is a different file.
* **Where**: ``$SHIPSIM_CACHE_DIR/response_tables``, else ``~/.cache/shipsim/response_tables`` (``XDG_CACHE_HOME``
  honoured); one file per key.
* **Written atomically, verified on read** by :mod:`shipsim.cache` (a magic line, the key, each array's dtype and
  shape, a SHA-256 of all of it and the data), and the table's length checked against M and the oversampling. A
  file that fails any check (truncated, damaged, another key) is ignored and the table recomputed and written
  again. A cache folder that cannot be made or written to is skipped: the run goes on with the computed table.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np

from .. import cache

#: the cache namespace (a folder under the cache root)
NAMESPACE = "response_tables"
_SOURCES = ("waveform.py", "dsp.py")


def cache_dir():
    """The cache folder: $SHIPSIM_CACHE_DIR/response_tables, else ~/.cache/shipsim/response_tables."""
    return cache.root() / NAMESPACE


def _code():
    """SHA-256 of the code that computes the table (read once per process by :func:`shipsim.cache.code_digest`)."""
    here = Path(__file__).parent
    return cache.code_digest(*(here / name for name in _SOURCES))


def key(pulse):
    """Hex key of a pulse's table: its type and every field value (``repr``), the table code, numpy and shipsim."""
    fields = {f.name: repr(getattr(pulse, f.name)) for f in dataclasses.fields(pulse)}
    return cache.key_of({"type": type(pulse).__qualname__, "fields": json.dumps(fields, sort_keys=True),
                         "code": _code()})


def load(pulse):
    """The cached (table, M, os) of ``pulse``, or None (no file, unreadable or failing a check)."""
    hit = cache.load(NAMESPACE, key(pulse))
    if hit is None or set(hit) != {"table", "m", "os"}:
        return None
    table, m, os_ = hit["table"], int(hit["m"]), int(hit["os"])
    if table.dtype != np.complex128 or table.ndim != 1 or table.size != 2 * m * os_ + 1:
        return None
    return np.array(table), m, os_


def store(pulse, value):
    """Write (table, M, os) of ``pulse`` atomically; returns the path, or None when the folder cannot be
    written (never raises on a file-system error)."""
    table, m, os_ = value
    return cache.store(NAMESPACE, key(pulse), {"table": np.asarray(table, np.complex128), "m": np.array(int(m)),
                                               "os": np.array(int(os_))})
