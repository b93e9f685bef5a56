"""A verified on-disk cache of numpy arrays, for results that are costly to compute and cheap to key (as numba
caches its kernels): the plates of a hull mesh (:mod:`shipsim.ship.points`), and the like.

* **Where**: ``$SHIPSIM_CACHE_DIR/<namespace>``, else ``~/.cache/shipsim/<namespace>`` (``XDG_CACHE_HOME``
  honoured); one file per key.
* **Key**: the caller's; :func:`key_of` hashes a JSON mapping of everything the result depends on (inputs, the
  bytes of the code that computes it via :func:`code_digest`, library versions).
* **Written atomically** (a temporary file in the same folder, then ``os.replace``); **verified on read**: a
  magic line, the key, each array's name, dtype and shape, and a SHA-256 of all of it and the data. A file that
  fails any check (truncated, damaged, another key) is a miss: the caller recomputes and stores again. A cache
  folder that cannot be made or written is skipped: the caller goes on with what it computed. No pickle: only
  plain numeric arrays are read back.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import numpy as np

#: first bytes of a cache file (format version 1)
MAGIC = b"shipsim-array-cache-1\n"
_DTYPES = ("<f8", "<i8", "<c16", "|b1")


def root():
    """The cache root: $SHIPSIM_CACHE_DIR, else $XDG_CACHE_HOME/shipsim or ~/.cache/shipsim."""
    env = os.environ.get("SHIPSIM_CACHE_DIR")
    if env:
        return Path(env).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "shipsim"


_DIGESTS = {}


def code_digest(*paths):
    """SHA-256 (hex) of the bytes of the given source files (the code a cached result depends on), read once per
    process for each set of paths: the code a process runs is the code it imported, whatever happens to the files
    later."""
    names = tuple(str(p) for p in paths)
    if names not in _DIGESTS:
        h = hashlib.sha256()
        for p in paths:
            h.update(Path(p).read_bytes())
        _DIGESTS[names] = h.hexdigest()
    return _DIGESTS[names]


def key_of(parts):
    """Hex key of a JSON-serialisable mapping of what a result depends on (numpy's and shipsim's versions are
    added here)."""
    from . import __version__

    text = json.dumps({**parts, "numpy": np.__version__, "shipsim": __version__}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()


def _path(namespace, key):
    return root() / namespace / f"{key}.bin"


def encode(key, arrays):
    """The bytes of a cache file holding ``arrays`` (name -> array) under ``key``."""
    meta, blobs = [], []
    for name, a in arrays.items():
        a = np.asarray(a)
        dt = {"f": "<f8", "i": "<i8", "u": "<i8", "c": "<c16", "b": "|b1"}[a.dtype.kind]
        b = np.ascontiguousarray(a, dtype=dt).tobytes()
        meta.append({"name": name, "dtype": dt, "shape": list(a.shape), "nbytes": len(b)})
        blobs.append(b)
    head = json.dumps({"key": key, "arrays": meta}).encode()
    body = len(head).to_bytes(4, "little") + head + b"".join(blobs)
    return MAGIC + hashlib.sha256(body).digest() + body


def decode(key, blob):
    """The arrays of a cache file's bytes (name -> array), or None when anything does not check out."""
    try:
        if not blob.startswith(MAGIC):
            return None
        digest, body = blob[len(MAGIC):len(MAGIC) + 32], blob[len(MAGIC) + 32:]
        if len(digest) != 32 or hashlib.sha256(body).digest() != digest:
            return None
        nh = int.from_bytes(body[:4], "little")
        head = json.loads(body[4:4 + nh].decode())
        if head.get("key") != key:
            return None
        out, pos, data = {}, 0, body[4 + nh:]
        for m in head["arrays"]:
            dt, shape, nbytes = m["dtype"], tuple(int(s) for s in m["shape"]), int(m["nbytes"])
            if dt not in _DTYPES or nbytes != int(np.prod(shape, dtype=np.int64)) * np.dtype(dt).itemsize:
                return None
            out[m["name"]] = np.frombuffer(bytearray(data[pos:pos + nbytes]), dtype=dt).reshape(shape)
            pos += nbytes
        return out if pos == len(data) else None
    except Exception:  # noqa: BLE001 - any damage is a miss
        return None


def load(namespace, key):
    """The cached arrays under ``key`` (name -> array), or None (no file, unreadable, or failing a check)."""
    try:
        blob = _path(namespace, key).read_bytes()
    except OSError:
        return None
    return decode(key, blob)


def store(namespace, key, arrays):
    """Write ``arrays`` under ``key`` atomically; returns the path, or None when the folder cannot be written
    (never raises on a file-system error)."""
    import tempfile

    path = _path(namespace, key)
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
        with os.fdopen(fd, "wb") as f:
            f.write(encode(key, arrays))
        os.replace(tmp, path)
        tmp = None
        return path
    except OSError:
        return None
    finally:
        if tmp is not None:
            try:
                os.unlink(tmp)
            except OSError:
                pass
