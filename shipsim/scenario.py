"""Scenario runs (the public entry point): ``scenario.run(cfg)`` -> :class:`RunResult`.

The work is done by the stages of :mod:`shipsim.pipeline` (build, simulate, process); this module re-exports the
names users call.
"""

from .pipeline.build import (BLOCK_PULSES, LIMITS, build_radar, build_scatterers, build_ship,  # noqa: F401
                             build_spectrum, plan, streams)
from .pipeline.run import AliasWarning, CaseResult, NoticeWarning, RunResult, run  # noqa: F401
