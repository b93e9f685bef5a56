"""The echo kernels (:mod:`shipsim.radar._kernels`) served by a helper process started before they are needed.

Importing numba and loading the kernels from its on-disk cache costs about 0.45 s of Python work in every new
process, more than the kernels themselves take in a short run. ``shipsim run`` therefore forks a
:class:`KernelWorker` first thing: the worker loads numba and the compressed-echo kernel while the run's own process
reads the scenario, plans it and synthesises the first motion; the run then sends each block's path table to the
worker and gets its echoes back. The worker runs the same compiled kernel on the same float64/complex128 arrays,
so the echoes are bit-identical to the in-process ones (tested).

Transport: the arrays of a call are copied into a shared anonymous memory map (:data:`SHARED_BYTES`, mapped
before the fork), where the worker reads them and fills the output in place; a small pickled message over a socket
pair says where they are. A call whose arrays do not fit (a mesh backend's many paths) runs in this process, as
does every call once the worker has died: silently, with the same results.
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

#: size of the shared memory of a worker started from now on [bytes] (virtual: pages are touched as used), split
#: into :attr:`KernelWorker.SLOTS` parts, one per call in flight; one block of the paper run needs 3.7 MB
SHARED_BYTES = 64 * 2**20

_ALIGN = 64
_LEN = struct.Struct("<Q")


def _send(sock, obj):
    """One message: its pickle's length, then the pickle (the messages are small: the arrays are in the shared
    memory)."""
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    sock.sendall(_LEN.pack(len(data)) + data)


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
    (n,) = _LEN.unpack(_recv_exact(sock, _LEN.size))
    return pickle.loads(_recv_exact(sock, n))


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
    """The worker's loop: (name, args) in, (True, None) or (False, exception) out, until the socket closes. The
    array arguments are in the shared memory and used in place there (the output too)."""
    _warm()
    while True:
        try:
            name, args = _recv(sock)
        except (EOFError, OSError):
            return
        try:
            if name not in ("compressed", "raw"):
                raise ValueError(f"kernel worker: no kernel {name!r}")
            _local(name)(*[a.view(shm) if isinstance(a, _InShared) else a for a in args])
            res = (True, None)
        except Exception as e:  # noqa: BLE001 - sent back to be raised in the run's process
            res = (False, e)
        try:
            _send(sock, res)
        except OSError:
            return


class KernelWorker:
    """A forked process serving :func:`shipsim.radar._kernels.compressed` and ``raw`` (see the module docstring).
    Use :func:`start`; call :meth:`close` when done (or use it as a context manager).

    :meth:`submit` starts a kernel there and returns at once, so this process can go on (the simulate stage
    prepares the next block meanwhile); calls are served in order, at most :data:`SLOTS` at a time (each in its
    own part of the shared memory)."""

    #: calls in flight at once (each has SHARED_BYTES / SLOTS of the shared memory)
    SLOTS = 2

    def __init__(self, shared_bytes=None):
        import collections
        import mmap
        import socket
        import weakref

        from ..forking import fork

        size = int(SHARED_BYTES if shared_bytes is None else shared_bytes)
        self._slot_bytes = size // self.SLOTS // _ALIGN * _ALIGN  # fixed for the worker's life, aligned
        self._flight = collections.deque()  # tickets sent, oldest first
        self._next_slot, self._lock, self._sock, self.pid = 0, threading.RLock(), None, None
        shm = mmap.mmap(-1, max(size, _ALIGN))  # anonymous and shared: the worker sees what this process writes
        try:
            mine, theirs = socket.socketpair()
        except BaseException:
            shm.close()
            raise

        def serve():
            mine.close()
            try:
                _serve(theirs, shm)
            except BaseException:  # noqa: BLE001 - the run falls back to its own kernels
                pass

        def adopt(pid):  # still with Ctrl-C held: the worker is recorded before an interrupt can arrive
            theirs.close()
            self.pid, self._sock, self._shm = pid, mine, shm
            ref = weakref.ref(self)
            # a process forked from here later (the figure child) must not hold the worker's socket open
            os.register_at_fork(after_in_child=lambda: ref() is not None and ref()._forget())

        try:
            fork(serve, ignore_sigint=True, in_parent=adopt)  # the run handles Ctrl-C; it kills the worker
        except BaseException:
            if self.pid is None:
                for x in (mine, theirs, shm):
                    x.close()
            raise

    def _forget(self):
        """In a process forked from this one: drop the worker's socket and memory here (the worker is not ours)."""
        sock, self._sock = self._sock, None
        if sock is not None:
            sock.close()
            self._shm.close()
        self._flight.clear()
        self.pid = None

    @property
    def alive(self):
        """True while the worker serves (False after :meth:`close`, or once a call found it gone)."""
        return self._sock is not None and self.pid is not None

    def compressed(self, *args):
        """:func:`shipsim.radar._kernels.compressed` (same arguments, same result) run by the worker."""
        return self.submit("compressed", args)()

    def raw(self, *args):
        """:func:`shipsim.radar._kernels.raw` (same arguments, same result) run by the worker."""
        return self.submit("raw", args)()

    def submit(self, name, args):
        """Start kernel ``name`` (``compressed`` or ``raw``) on ``args`` (its arguments, ``out`` last) in the worker;
        returns a callable that waits for it and returns ``out``, filled as the kernel here would fill it."""
        with self._lock:
            ticket = _Ticket(self, name, args)
            if self._sock is None:
                return ticket
            while len(self._flight) >= self.SLOTS and self._sock is not None:
                self._receive(self._flight[0])  # its error, if any, stays with its own ticket
            if self._sock is None:  # the worker died meanwhile
                return ticket
            slot = self._next_slot
            ticket.placed = self._placed(args, slot) if isinstance(args[-1], np.ndarray) else None
            if ticket.placed is None:  # too big for the shared memory: copying it through the socket would take
                return ticket          # longer than loading numba here, where it then runs
            try:
                _send(self._sock, (name, ticket.placed))
            except OSError:  # the worker is gone: the kernels here give the same result
                self.close()
                return ticket
            except BaseException:  # Ctrl-C mid-message: the connection is out of step, never reused
                self.close()
                raise
            self._next_slot = (slot + 1) % self.SLOTS
            ticket.sent = True
            self._flight.append(ticket)
            return ticket

    def _placed(self, args, slot):
        """``args`` with its arrays copied into shared-memory slot ``slot`` (None if they do not fit)."""
        size = self._slot_bytes
        if sum(a.nbytes + _ALIGN for a in args if isinstance(a, np.ndarray)) > size:
            return None
        placed, off = [], slot * size
        for a in args:
            if isinstance(a, np.ndarray):
                spec = _InShared(off, a.shape, a.dtype)
                spec.view(self._shm)[...] = a
                placed.append(spec)
                off += -(-a.nbytes // _ALIGN) * _ALIGN
            else:
                placed.append(a)
        return placed

    def _receive(self, ticket):
        """Receive the replies up to ``ticket``'s (they come in order), each into its own ticket."""
        while ticket in self._flight:
            t = self._flight.popleft()
            try:
                ok, res = _recv(self._sock)
            except (OSError, EOFError):  # the worker is gone: this and every later call run here
                self.close()
                return
            except BaseException:
                self.close()
                raise
            if ok:
                out = t.args[-1]  # the kernels fill their ``out`` argument in place and return it
                out[...] = t.placed[-1].view(self._shm)
                t.result = out
            else:
                t.error = res

    def close(self):
        """Stop the worker now (it holds nothing that must be saved) and reap it; calls still in flight then run
        in this process. Safe to call again, also after an interrupted close."""
        pid = self.pid
        if pid is None:
            return
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        finally:
            try:
                os.waitpid(pid, 0)
            except ChildProcessError:
                pass
            self.pid = None
            for t in self._flight:
                t.sent = False
            self._flight.clear()
            sock, self._sock = self._sock, None
            if sock is not None:
                sock.close()
                self._shm.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


class _Ticket:
    """A kernel call submitted to a :class:`KernelWorker`; calling it waits for the result."""

    def __init__(self, worker, name, args):
        self.worker, self.name, self.args = worker, name, args
        self.placed, self.sent, self.result, self.error = None, False, None, None

    def wait(self):
        with self.worker._lock:
            if self.sent and self.result is None and self.error is None:
                self.worker._receive(self)
            if self.error is not None:
                raise self.error
            if self.result is None:  # never sent, or the worker died first: here
                self.result = _local(self.name)(*self.args)
                self.sent = False
            return self.result

    __call__ = wait


def start(shared_bytes=None):
    """A started :class:`KernelWorker` (``shared_bytes``: its shared memory, default :data:`SHARED_BYTES`), or
    None: where :data:`ENABLED` is False, where numba is imported here already (then the kernels load quickly
    here, and numba's threading layer must not be forked), where other threads run (a fork copies only this one),
    or where the fork fails. numpy, which both processes need, is imported before the fork, so only once."""
    if not ENABLED or "numba" in sys.modules or threading.active_count() > 1:
        return None
    try:
        return KernelWorker(shared_bytes)
    except OSError:
        return None
