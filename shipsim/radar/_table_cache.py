"""On-disk cache of the compressed-pulse response table (:attr:`shipsim.radar.waveform.LFMPulse.response_table`),
as numba caches its kernels: computing the table costs about 0.06 s of every run (the matched filter of 256
fractional delays), reading it back about 1 ms.

* **Key**: every field of the pulse (``repr`` of each value, so 1e8 and 100000000.0 agree and 1e8 and 1.0000001e8
  do not), the code that computes the table (the bytes of ``waveform.py`` and ``dsp.py``), numpy's version (its
  FFT) and shipsim's; a change to any of them is a different file.
* **Where**: ``$SHIPSIM_CACHE_DIR/response_tables``, else ``~/.cache/shipsim/response_tables`` (``XDG_CACHE_HOME``
  honoured); one file per key.
* **Written atomically** (a temporary file in the same folder, then ``os.replace``), **verified on read**: a
  magic line, the key, the table's length and M and oversampling, and a SHA-256 of all of them and the data. A
  file that fails any check (truncated, damaged, another key) is ignored and the table recomputed and written
  again. A cache folder that cannot be made or written to is skipped: the run goes on with the computed table.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import numpy as np

#: first bytes of a cache file (format version 1)
MAGIC = b"shipsim-response-table-1\n"
_SOURCES = ("waveform.py", "dsp.py")
_code_digest = None


def cache_dir():
    """The cache folder: $SHIPSIM_CACHE_DIR/response_tables, else ~/.cache/shipsim/response_tables."""
    env = os.environ.get("SHIPSIM_CACHE_DIR")
    if env:
        return Path(env).expanduser() / "response_tables"
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "shipsim" / "response_tables"


def _code():
    """SHA-256 of the code that computes the table (read once per process)."""
    global _code_digest
    if _code_digest is None:
        h = hashlib.sha256()
        here = Path(__file__).parent
        for name in _SOURCES:
            h.update((here / name).read_bytes())
        _code_digest = h.hexdigest()
    return _code_digest


def key(pulse):
    """Hex key of a pulse's table: its type and every field value, the table code, numpy and shipsim."""
    import dataclasses

    from .. import __version__

    fields = {f.name: repr(getattr(pulse, f.name)) for f in dataclasses.fields(pulse)}
    text = json.dumps({"type": type(pulse).__qualname__, "fields": fields, "code": _code(),
                       "numpy": np.__version__, "shipsim": __version__}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()


def _path(k):
    return cache_dir() / f"{k}.bin"


def _encode(k, table, m, os_):
    head = json.dumps({"key": k, "n": int(table.size), "m": int(m), "os": int(os_)}).encode()
    data = np.ascontiguousarray(table, dtype="<c16").tobytes()
    body = len(head).to_bytes(4, "little") + head + data
    return MAGIC + hashlib.sha256(body).digest() + body


def _decode(k, blob):
    """(table, M, os) from a cache file's bytes, or None when anything does not check out."""
    try:
        if not blob.startswith(MAGIC):
            return None
        digest, body = blob[len(MAGIC):len(MAGIC) + 32], blob[len(MAGIC) + 32:]
        if len(digest) != 32 or hashlib.sha256(body).digest() != digest:
            return None
        nh = int.from_bytes(body[:4], "little")
        head = json.loads(body[4:4 + nh].decode())
        data = body[4 + nh:]
        n, m, os_ = int(head["n"]), int(head["m"]), int(head["os"])
        if head["key"] != k or len(data) != 16 * n or n != 2 * m * os_ + 1:
            return None
        table = np.frombuffer(bytearray(data), dtype="<c16").astype(np.complex128, copy=False)
        return table, m, os_
    except Exception:  # noqa: BLE001 - any damage is a miss
        return None


def load(pulse):
    """The cached (table, M, os) of ``pulse``, or None (no file, unreadable or failing a check)."""
    k = key(pulse)
    try:
        blob = _path(k).read_bytes()
    except OSError:
        return None
    return _decode(k, blob)


def store(pulse, value):
    """Write (table, M, os) of ``pulse`` atomically; returns the path, or None when the folder cannot be
    written (never raises on a file-system error)."""
    import tempfile

    k = key(pulse)
    path = _path(k)
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
        with os.fdopen(fd, "wb") as f:
            f.write(_encode(k, *value))
        os.replace(tmp, path)
        return path
    except OSError:
        if tmp is not None:
            try:
                os.unlink(tmp)
            except OSError:
                pass
        return None
