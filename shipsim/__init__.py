"""shipsim: radar micro-Doppler of a ship in a seaway.

Stages (one subpackage each, see docs/conventions.md for frames and signs):

* :mod:`shipsim.sea`     -- wave spectra, sea states, directional spreading, encounter frequency
* :mod:`shipsim.motion`  -- response amplitude operators and motion-series synthesis
* :mod:`shipsim.ship`    -- ship particulars and point-scatterer models
* :mod:`shipsim.radar`   -- waveform, echo synthesis, range compression, micro-Doppler processing
* :mod:`shipsim.rt`      -- the only place that touches Sionna RT / Mitsuba / Dr.Jit (imported lazily)

Importing :mod:`shipsim` is light: it never imports sionna, mitsuba or drjit.
"""

__version__ = "0.1.0"  # the one version source: pyproject.toml reads it (dynamic version, [tool.setuptools.dynamic])

from .errors import ShipsimError, ConfigError  # noqa: F401
