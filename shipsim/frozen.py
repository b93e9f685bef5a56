"""Read-only containers for what a run's plan carries (:mod:`shipsim.pipeline.plan`): a stage cannot change what
the next one reads. numpy only. A :class:`FrozenMap` is read-only again after a pickle round trip; a numpy array
is not (numpy does not keep the flag): a plan is built where it is used, never sent to another process (a sweep's
workers receive their member's scenario mapping and plan it themselves)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np


def frozen_array(a, dtype=None):
    """A read-only copy of ``a`` (as ``dtype``)."""
    out = np.array(a, dtype=dtype)
    out.setflags(write=False)
    return out


class FrozenMap(Mapping):
    """A read-only mapping (name -> value) with the order it was given; its values are made read-only by
    :func:`freeze` (arrays as read-only copies, nested mappings and lists too). ``dict(m)`` gives a plain dict."""

    __slots__ = ("_d",)

    def __init__(self, items=(), **kw):
        d = dict(items, **kw)
        object.__setattr__(self, "_d", {k: freeze(v) for k, v in d.items()})

    def __getitem__(self, key):
        return self._d[key]

    def __iter__(self):
        return iter(self._d)

    def __len__(self):
        return len(self._d)

    def __setattr__(self, name, value):
        raise AttributeError(f"{type(self).__name__} is read-only")

    def __repr__(self):
        return f"{type(self).__name__}({self._d!r})"

    def __reduce__(self):
        return type(self), (self._d,)


def freeze(v):
    """``v`` made read-only all the way down: mappings -> :class:`FrozenMap`, lists and tuples -> tuples, arrays
    -> read-only copies; anything else as it is."""
    if isinstance(v, FrozenMap):
        return v
    if isinstance(v, Mapping):
        return FrozenMap(v)
    if isinstance(v, (list, tuple)):
        return tuple(freeze(x) for x in v)
    if isinstance(v, np.ndarray):
        return frozen_array(v)
    return v
