"""shipsim: radar micro-Doppler of a ship in a seaway.

Stages (one subpackage each, see docs/conventions.md for frames and signs):

* :mod:`shipsim.sea`     -- wave spectra, sea states, directional spreading, encounter frequency
* :mod:`shipsim.motion`  -- response amplitude operators and motion-series synthesis
* :mod:`shipsim.ship`    -- ship particulars and point-scatterer models
* :mod:`shipsim.radar`   -- waveform, echo synthesis, range compression, micro-Doppler processing
* :mod:`shipsim.clutter` -- sea clutter (mean reflectivity, compound-K texture, Doppler)
* :mod:`shipsim.em`      -- physical optics of triangle facets
* :mod:`shipsim.rt`      -- the Mitsuba / Dr.Jit runtime (LLVM discovery, meshes and ray tests from arrays, scene files)
* :mod:`shipsim.backends` -- propagation backends (free space, image method, Sionna RT, physical optics, plug-ins)
* :mod:`shipsim.pipeline` -- build (scenario -> typed plan), simulate, process, run

Importing :mod:`shipsim` is light: it never imports sionna, mitsuba or drjit (only the backends that need them do,
when a run uses them).
"""

__version__ = "0.1.0"  # the one version source: pyproject.toml reads it (dynamic version, [tool.setuptools.dynamic])

from .errors import ShipsimError, ConfigError  # noqa: F401
