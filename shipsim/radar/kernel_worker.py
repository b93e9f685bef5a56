"""The echo kernels (:mod:`shipsim.radar._kernels`) served by a helper process started before they are needed.

Importing numba and loading the kernels from its on-disk cache costs about 0.45 s of Python work in every new
process, more than the kernels themselves take in a short run. ``shipsim run`` therefore forks a
:class:`KernelWorker` first thing: the worker loads numba and the compressed-echo kernel while the run's own process
reads the scenario, plans it and synthesises the first motion; the run then sends each block's path table to the
worker and gets its echoes back. The worker runs the same compiled kernel on the same float64/complex128 arrays,
so the echoes are bit-identical to the in-process ones (tested).

Transport: the arrays of a call are copied into a shared anonymous memory map (:data:`SHARED_BYTES`, mapped
before the fork), where the worker reads them and fills the output in place; a small pickled message over a socket
pair says where they are. A call whose arrays do not fit travels whole over the socket (pickle protocol 5, arrays
out of band). A worker that has died is replaced by the kernels in this process, silently and with the same
results.
The worker ignores Ctrl-C (the run's process handles it) and ends when its socket closes or :meth:`close` kills it.

Anything with the kernels' call signatures can be passed as ``kernels`` to :func:`shipsim.pipeline.run.run`
(None: the kernels in this process).
"""

from __future__ import annotations

import os
import pickle
import signal
import struct
import sys
import threading

import numpy as np

#: start the worker only where os.fork exists (elsewhere :func:`start` returns None: the kernels run in-process)
ENABLED = hasattr(os, "fork")

#: size of the shared memory the arrays of one call are copied into [bytes] (virtual: pages are touched as used);
#: one block of the paper run needs 3.7 MB
SHARED_BYTES = 64 * 2**20

_ALIGN = 64
_HDR = struct.Struct("<QQ")  # pickle length, number of out-of-band buffers
_LEN = struct.Struct("<Q")


def _send(sock, obj):
    bufs = []
    data = pickle.dumps(obj, protocol=5, buffer_callback=bufs.append)
    raws = [b.raw() for b in bufs]
    sock.sendall(_HDR.pack(len(data), len(raws)) + b"".join(_LEN.pack(r.nbytes) for r in raws))
    sock.sendall(data)
    for r in raws:
        sock.sendall(r)


def _recv_exact(sock, n):
    buf = bytearray(n)
    view = memoryview(buf)
    got = 0
    while got < n:
        k = sock.recv_into(view[got:])
        if k == 0:
            raise EOFError("kernel worker: connection closed")
        got += k
    return buf


def _recv(sock):
    n, nb = _HDR.unpack(_recv_exact(sock, _HDR.size))
    sizes = [_LEN.unpack_from(_recv_exact(sock, _LEN.size))[0] for _ in range(nb)]
    data = _recv_exact(sock, n)
    bufs = [_recv_exact(sock, s) for s in sizes]
    return pickle.loads(data, buffers=bufs)


def _local(name):
    from . import _kernels

    return getattr(_kernels, name)


def _warm():
    """Load the compressed-echo kernel from numba's cache (compiling it on a first run) with a tiny call."""
    out = np.zeros((1, 4), dtype=np.complex128)
    _local("compressed")(np.zeros((1, 1)), np.zeros((1, 1), dtype=np.complex128), 1.0, 1.0, 0.0,
                         np.zeros((3, 3), dtype=np.complex128), 1.0, 2, 4, out)


class _InShared:
    """An array argument placed in the shared memory: byte ``offset``, ``shape``, ``dtype``."""

    __slots__ = ("offset", "shape", "dtype")

    def __init__(self, offset, shape, dtype):
        self.offset, self.shape, self.dtype = offset, shape, dtype

    def __reduce__(self):
        return _InShared, (self.offset, self.shape, self.dtype)

    def view(self, shm):
        return np.ndarray(self.shape, dtype=self.dtype, buffer=shm, offset=self.offset)


def _serve(sock, shm):
    """The worker's loop: (name, args) in, (True, result) or (False, exception) out, until the socket closes.
    Arguments in the shared memory are used in place there (the output too: the result is then None)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the run's to handle; it closes or kills this process
    _warm()
    while True:
        try:
            name, args = _recv(sock)
        except (EOFError, OSError):
            return
        try:
            if name not in ("compressed", "raw"):
                raise ValueError(f"kernel worker: no kernel {name!r}")
            shared = isinstance(args[-1], _InShared)
            args = [a.view(shm) if isinstance(a, _InShared) else a for a in args]
            out = _local(name)(*args)
            res = (True, None if shared else out)
        except Exception as e:  # noqa: BLE001 - sent back to be raised in the run's process
            res = (False, e)
        try:
            _send(sock, res)
        except OSError:
            return


class KernelWorker:
    """A forked process serving :func:`shipsim.radar._kernels.compressed` and ``raw`` (see the module docstring).
    Use :func:`start`; call :meth:`close` when done (or use it as a context manager)."""

    def __init__(self):
        import mmap
        import socket

        for stream in (sys.stdout, sys.stderr):  # nothing buffered here may be written twice
            stream.flush()
        shm = mmap.mmap(-1, SHARED_BYTES)  # anonymous and shared: the worker sees what this process writes
        mine, theirs = socket.socketpair()
        pid = os.fork()
        if pid == 0:  # the worker: never returns, never runs the parent's exit handlers
            try:
                mine.close()
                _serve(theirs, shm)
            except BaseException:  # noqa: BLE001 - the run falls back to its own kernels
                pass
            finally:
                os._exit(0)
        theirs.close()
        self.pid, self._sock, self._shm, self._lock = pid, mine, shm, threading.Lock()

    @property
    def alive(self):
        """True while the worker serves (False after :meth:`close`, or once a call found it gone)."""
        return self._sock is not None

    def compressed(self, *args):
        """:func:`shipsim.radar._kernels.compressed` (same arguments, same result) run by the worker."""
        return self._call("compressed", args)

    def raw(self, *args):
        """:func:`shipsim.radar._kernels.raw` (same arguments, same result) run by the worker."""
        return self._call("raw", args)

    def _placed(self, args):
        """``args`` with its arrays copied into the shared memory (None if they do not fit)."""
        arrays = [a for a in args if isinstance(a, np.ndarray)]
        if sum(a.nbytes + _ALIGN for a in arrays) > SHARED_BYTES:
            return None
        placed, off = [], 0
        for a in args:
            if isinstance(a, np.ndarray):
                spec = _InShared(off, a.shape, a.dtype)
                spec.view(self._shm)[...] = a
                placed.append(spec)
                off += -(-a.nbytes // _ALIGN) * _ALIGN
            else:
                placed.append(a)
        return placed

    def _call(self, name, args):
        with self._lock:
            if self._sock is not None:
                try:
                    placed = self._placed(args) if isinstance(args[-1], np.ndarray) else None
                    _send(self._sock, (name, placed if placed is not None else args))
                    ok, res = _recv(self._sock)
                    if ok:
                        out = args[-1]  # the kernels fill their ``out`` argument in place and return it
                        out[...] = placed[-1].view(self._shm) if placed is not None else res
                        return out
                except (OSError, EOFError):  # the worker is gone: the kernels here give the same result
                    self.close()
                except BaseException:  # Ctrl-C mid-exchange: the connection is out of step, never reused
                    self.close()
                    raise
                else:
                    raise res
        return _local(name)(*args)

    def close(self):
        """Stop the worker now (it holds nothing that must be saved) and reap it."""
        sock, self._sock = self._sock, None
        if sock is None:
            return
        sock.close()
        self._shm.close()
        try:
            os.kill(self.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        try:
            os.waitpid(self.pid, 0)
        except ChildProcessError:
            pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


def start():
    """A started :class:`KernelWorker`, or None: where :data:`ENABLED` is False, where numba is imported here
    already (then the kernels load quickly here, and numba's threading layer must not be forked), where other
    threads run (a fork copies only this one), or where the fork fails. numpy, which both processes need, is
    imported before the fork, so only once."""
    if not ENABLED or "numba" in sys.modules or threading.active_count() > 1:
        return None
    try:
        return KernelWorker()
    except OSError:
        return None
