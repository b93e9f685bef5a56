"""WMO sea-state code table with representative significant wave heights and modal periods.

Hs ranges: WMO sea-state code 3700 (WMO-No. 306, Manual on Codes). Representative values: the mean Hs and the
most probable modal (peak) period of the open-ocean North Atlantic table of Lee & Bales (1985), reproduced in
Fossen, *Handbook of Marine Craft Hydrodynamics and Motion Control* (2011), Table 8.3, and NATO STANAG 4194.
For code 9 (Hs > 14 m) the lower bound 14 m is used as representative.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import short_repr


@dataclass(frozen=True)
class SeaState:
    """One row of the sea-state table. Heights [m], periods [s]."""

    code: int
    description: str
    hs_min: float
    hs_max: float
    hs: float  # representative significant wave height [m]
    tp: float | None  # most probable modal period [s] (None where the table gives none)


SEA_STATES = {
    0: SeaState(0, "calm (glassy)", 0.0, 0.0, 0.0, None),
    1: SeaState(1, "calm (rippled)", 0.0, 0.1, 0.05, None),
    2: SeaState(2, "smooth (wavelets)", 0.1, 0.5, 0.3, 7.5),
    3: SeaState(3, "slight", 0.5, 1.25, 0.88, 7.5),
    4: SeaState(4, "moderate", 1.25, 2.5, 1.88, 8.8),
    5: SeaState(5, "rough", 2.5, 4.0, 3.25, 9.7),
    6: SeaState(6, "very rough", 4.0, 6.0, 5.0, 12.4),
    7: SeaState(7, "high", 6.0, 9.0, 7.5, 15.0),
    8: SeaState(8, "very high", 9.0, 14.0, 11.5, 16.4),
    9: SeaState(9, "phenomenal", 14.0, float("inf"), 14.0, 20.0),
}


def sea_state(code):
    """Return the :class:`SeaState` for WMO code 0-9; ``ValueError`` naming ``code`` otherwise."""
    try:
        c = int(code)
        if c != code:
            raise ValueError
    except (TypeError, ValueError, OverflowError):
        raise ValueError(f"code: must be an integer 0-9, got {short_repr(code)}") from None
    if c not in SEA_STATES:
        raise ValueError(f"code: must be an integer 0-9, got {short_repr(code)}")
    return SEA_STATES[c]
