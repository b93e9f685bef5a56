"""Registry of propagation backends: one door for the built-ins, code that registers, and installed plug-ins.

* built-ins: ``name -> "module:Class"`` below, imported only when a run uses them;
* :func:`register` from user code, before the run;
* an installed package's entry point in the group :data:`ENTRY_POINT_GROUP` (``shipsim.backends``), e.g. in its
  ``pyproject.toml``::

      [project.entry-points."shipsim.backends"]
      half_gain = "my_package.backends:HalfGainBackend"

Every class is checked when it is registered or first loaded (:func:`validate`): a subclass of
:class:`shipsim.backends.base.Backend` whose ``name`` is the registered name, with ``paths`` defined, a pydantic
``options_model`` or None, ``requires`` a tuple of module names and a one-line ``description``. Entry points are
scanned only when a name is not a built-in or registered one (scanning the installed packages costs time), and
once per process (:func:`refresh` scans again).
"""

from __future__ import annotations

import importlib
import re

#: the entry-point group through which installed packages add backends
ENTRY_POINT_GROUP = "shipsim.backends"

_BUILTIN = {
    "free_space": "shipsim.backends.free_space:FreeSpaceBackend",
    "image_method": "shipsim.backends.image_method:ImageMethodBackend",
    "sionna": "shipsim.backends.sionna:SionnaBackend",
    "po": "shipsim.backends.po:PoBackend",
}
_NAME_RE = re.compile(r"^[a-z][a-z0-9_]{0,63}$")
_registered = {}  # name -> class (validated)
_loaded = {}  # name -> class, built-ins and entry points once imported and validated
_entry = None  # name -> importlib.metadata.EntryPoint, scanned on first need


def _entry_points():
    global _entry
    if _entry is None:
        from importlib.metadata import entry_points

        found = {}
        for ep in entry_points(group=ENTRY_POINT_GROUP):
            if ep.name not in _BUILTIN and ep.name not in found:  # a built-in name cannot be taken over
                found[ep.name] = ep
        _entry = found
    return _entry


def refresh():
    """Scan the installed packages' entry points again (after installing a plug-in in a running process)."""
    global _entry
    _entry = None
    for name in [n for n in _loaded if n not in _BUILTIN]:
        del _loaded[name]


def names(plugins=True):
    """Backend names: built-ins, registered ones, then (with ``plugins``) installed entry points."""
    out = list(_BUILTIN) + [n for n in _registered if n not in _BUILTIN]
    if plugins:
        out += [n for n in _entry_points() if n not in out]
    return tuple(out)


def known(name):
    """True when ``name`` is a backend (entry points scanned only when it is not a built-in or registered)."""
    return name in _BUILTIN or name in _registered or name in _entry_points()


def validate(name, cls):
    """Check that ``cls`` is a backend class for ``name`` (module docstring); returns it, else raises
    ``ValueError`` naming what is wrong."""
    from pydantic import BaseModel

    from .base import Backend

    if not isinstance(name, str) or not _NAME_RE.match(name):
        raise ValueError(f"name: a backend name is lower case letters, digits and '_' (starting with a letter), "
                         f"got {name!r}")
    what = f"backend {name!r}"
    if not (isinstance(cls, type) and issubclass(cls, Backend)):
        raise ValueError(f"{what}: must be a subclass of shipsim.backends.base.Backend, got {cls!r}")
    if cls.name != name:
        raise ValueError(f"{what}: its class {cls.__qualname__} has name {cls.name!r}; they must agree")
    if cls.paths is Backend.paths:
        raise ValueError(f"{what}: {cls.__qualname__} does not define paths(block)")
    om = cls.options_model
    if om is not None and not (isinstance(om, type) and issubclass(om, BaseModel)):
        raise ValueError(f"{what}: options_model must be a pydantic model class or None, got {om!r}")
    if not (isinstance(cls.requires, tuple) and all(isinstance(m, str) for m in cls.requires)):
        raise ValueError(f"{what}: requires must be a tuple of module names, got {cls.requires!r}")
    if not isinstance(cls.description, str) or "\n" in cls.description.strip():
        raise ValueError(f"{what}: description must be one line of text, got {cls.description!r}")
    return cls


def register(name, cls):
    """Register the backend class ``cls`` under ``name`` (checked by :func:`validate`). Taking an existing name
    is refused."""
    if name in _BUILTIN or name in _registered:
        raise ValueError(f"name: backend {name!r} is already registered")
    _registered[name] = validate(name, cls)


def unregister(name):
    """Remove a backend registered with :func:`register` (built-ins and entry points cannot be removed)."""
    if name in _BUILTIN:
        raise ValueError(f"name: {name!r} is a built-in backend")
    _registered.pop(name, None)


def origin(name):
    """Where ``name`` comes from: 'built-in', 'registered', or 'entry point <value>'."""
    if name in _BUILTIN:
        return "built-in"
    if name in _registered:
        return "registered"
    ep = _entry_points().get(name)
    return f"entry point {ep.value}" if ep is not None else "unknown"


def get(name):
    """The backend class of ``name`` (imports its module; validated once). Raises ``ValueError`` for an unknown
    name or a class that fails :func:`validate`."""
    if name in _registered:
        return _registered[name]
    if name in _loaded:
        return _loaded[name]
    if name in _BUILTIN:
        mod, _, attr = _BUILTIN[name].partition(":")
        cls = getattr(importlib.import_module(mod), attr)
    elif name in _entry_points():
        ep = _entry_points()[name]
        try:
            cls = ep.load()
        except Exception as e:  # noqa: BLE001 - a broken plug-in is reported in one line
            raise ValueError(f"backend {name!r}: its entry point {ep.value} does not load "
                             f"({type(e).__name__}: {e})") from None
    else:
        raise ValueError(f"name: unknown backend {name!r}, expected one of {list(names())}")
    _loaded[name] = validate(name, cls)
    return cls


def describe():
    """One row per backend: dicts with name, description, origin, available (bool) and why (when not). The
    description is read from the class, so each backend's module is imported (not its ``requires``)."""
    rows = []
    for n in names():
        try:
            cls = get(n)
        except ValueError as e:
            rows.append({"name": n, "description": "", "origin": origin(n), "available": False, "why": str(e)})
            continue
        ok, why = cls.available()
        rows.append({"name": n, "description": cls.description, "origin": origin(n), "available": ok,
                     "why": why})
    return rows
