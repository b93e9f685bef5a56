"""Sanity against the world (issue 19, part 6): the LCU 1610's aspect-averaged RCS against Skolnik's empirical
ship formula sigma ~ 52 f_MHz^0.5 D_kt^1.5 [m^2] (Skolnik, Introduction to Radar Systems, 3rd ed., sec. 2.7:
naval ships at low grazing angles), expected within +-10 dB."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shipsim.constants import C0
from shipsim.ship import model, points


def skolnik_rcs(f_hz, displacement_kt):
    """Skolnik's empirical ship RCS [m^2] at ``f_hz`` [Hz] for a full-load displacement [kt]."""
    return 52.0 * math.sqrt(f_hz / 1e6) * displacement_kt ** 1.5


@pytest.mark.parametrize("f_hz", [3.0e9, 9.4e9])
def test_aspect_averaged_rcs_within_10_db_of_skolnik(f_hz):
    hull = model.lcu1610()
    grazing = math.atan2(20.0, 5000.0)  # the default radar: 20 m up, 5 km
    s = points.hull_points(hull, C0 / f_hz, grazing_rad=grazing)
    mean = float(np.mean(points.aspect_rcs(s, np.arange(0.0, 360.0, 0.5), grazing_rad=grazing)))
    want = skolnik_rcs(f_hz, hull.mass / 1e6)  # mass [kg] -> kilotonnes
    assert hull.mass == pytest.approx(381e3, rel=0.01)
    assert abs(10 * math.log10(mean / want)) < 10.0, (10 * math.log10(mean), 10 * math.log10(want))
