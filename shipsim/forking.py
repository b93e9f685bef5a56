"""One way to fork a helper process (the figure child of :mod:`shipsim.plotting`, the kernel worker of
:mod:`shipsim.radar.kernel_worker`): standard streams flushed first, so nothing buffered is written twice; Ctrl-C
held across the fork, so that neither process can be interrupted before it knows which one it is; the child ends
with ``os._exit``, never running the parent's code or exit handlers.
"""

from __future__ import annotations

import os
import signal
import sys
import warnings


def fork(child, *, ignore_sigint=False, in_parent=None):
    """Fork; in the child run ``child()`` and end the process with the exit code it returns (0 for None; 1 if it
    raises). In the parent call ``in_parent(pid)`` while Ctrl-C is still held (to record the child before an
    interrupt can arrive), and return the child's pid. ``ignore_sigint``: the child ignores Ctrl-C (its parent
    stops it)."""
    for stream in (sys.stdout, sys.stderr):
        stream.flush()
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)  # Python >= 3.12 warns on fork with threads
            pid = os.fork()
        if pid == 0:
            code = 1
            try:
                if ignore_sigint:
                    signal.signal(signal.SIGINT, signal.SIG_IGN)
                signal.pthread_sigmask(signal.SIG_SETMASK, old)
                code = child() or 0
            finally:
                os._exit(code)
        if in_parent is not None:
            in_parent(pid)
        return pid
    finally:  # the parent only: the child has ended above
        signal.pthread_sigmask(signal.SIG_SETMASK, old)
