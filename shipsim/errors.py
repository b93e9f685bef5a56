"""Exception types. Every user-facing error is one line naming the key/file and the bad value."""


class ShipsimError(Exception):
    """Base class of shipsim's user-facing errors (the CLI prints them on one line, exit code 2)."""


class ConfigError(ShipsimError, ValueError):
    """A configuration value, file or table is invalid. The message names the key path or file."""


def short_repr(value, n=80):
    """``repr(value)`` on one line and at most ``n`` characters (cut with a trailing '...'), for error messages.
    Containers are shown through :mod:`reprlib` (bounded depth and length), so a huge or alias-expanded YAML value
    is never expanded whole to build its message."""
    import re
    import reprlib

    try:
        if isinstance(value, (str, bytes, int, float, complex, bool, type(None))):
            r = repr(value) if not isinstance(value, (str, bytes)) or len(value) <= 4 * n else repr(value[: 2 * n])
        else:
            rp = reprlib.Repr()
            rp.maxlevel, rp.maxlist, rp.maxdict, rp.maxtuple, rp.maxset = 3, 6, 6, 6, 6
            rp.maxstring = rp.maxother = rp.maxlong = n
            r = rp.repr(value)
    except Exception:  # noqa: BLE001 - a repr that fails still gives a message
        r = f"<{type(value).__name__}>"
    r = re.sub(r"\s*\n\s*", " ", r)
    return r if len(r) <= n else r[: max(0, n - 3)] + "..."


def check_count(name, value):
    """Return ``int(value)``; raise a plain ``ValueError`` naming ``name`` (the caller's parameter) unless
    ``value`` is an integer >= 1."""
    try:
        n = int(value)
    except (TypeError, ValueError, OverflowError):
        n = 0
    if n < 1:
        raise ValueError(f"{name}: must be an integer >= 1, got {short_repr(value)}")
    return n


def check_positive(name, value, allow_zero=False):
    """Return ``float(value)``; raise a plain ``ValueError`` naming ``name`` (the caller's parameter) unless
    ``value`` is a finite number > 0 (>= 0 with ``allow_zero``)."""
    import math

    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: must be a number, got {short_repr(value)}") from None
    if not math.isfinite(v) or (v < 0 if allow_zero else v <= 0):
        raise ValueError(f"{name}: must be {'>= 0' if allow_zero else '> 0'}, got {short_repr(value)}")
    return v


def human_duration(seconds):
    """A duration for people in messages: '40 s' (below 90 s), '3 min' (below 90 min), '1.5 h'."""
    if seconds < 90:
        return f"{max(1, round(seconds))} s"
    if seconds < 5400:
        return f"{round(seconds / 60)} min"
    return f"{seconds / 3600:.1f} h"


def caused_by_ctrl_c(e):
    """Whether the exception ``e`` stands for a Ctrl-C: a KeyboardInterrupt in its chain of causes (Python wraps
    one raised inside a class body being built in a RuntimeError, numba one raised while it loads a cached kernel
    in a SystemError)."""
    seen = set()
    while e is not None and id(e) not in seen:
        if isinstance(e, KeyboardInterrupt):
            return True
        seen.add(id(e))
        e = e.__cause__ or e.__context__
    return False
