"""docs/inputs.md: every example file on the page loads as written, and means what the page says it means."""

import argparse
import math
import re
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
DOC = (ROOT / "docs" / "inputs.md").read_text()


def _block(lang, i):
    return re.findall(rf"```{lang}\n(.*?)```", DOC, re.S)[i]


def test_the_page_has_the_examples_this_test_reads():
    assert len(re.findall(r"```csv\n", DOC)) == 2 and len(re.findall(r"```yaml\n", DOC)) == 2


@pytest.mark.parametrize("lang", ["csv", "yaml"])
def test_the_scatterer_examples_load_and_mean_the_same(tmp_path, lang):
    from shipsim.ship.scatterers import load_scatterers

    f = tmp_path / f"points.{lang}"
    f.write_text(_block(lang, 0))
    s = load_scatterers(f)
    assert s.labels == ("bow", "mast_top", "side_plate")
    np.testing.assert_array_equal(s.positions, [[12.0, 0.0, 1.5], [-3.0, 0.0, 9.0], [-6.0, -2.5, 3.0]])
    np.testing.assert_array_equal(s.rcs, [5.0, 1.0, 40.0])
    # the lobed plate: sigma = rcs cos^p(theta) monostatic, theta from its axis (-y, starboard); 0 behind it
    p, theta = 20.0, math.radians(10.0)
    radar = np.array([-6.0, -2.5 - 1000 * math.cos(theta), 3.0 + 1000 * math.sin(theta)])
    R = np.eye(3)[None]
    pts = s.positions[None]
    amp = s.aspect_factor(R, pts, radar, radar, np.arange(3))
    assert amp[0, 2] ** 2 == pytest.approx(math.cos(theta) ** p, rel=1e-6)
    if lang == "csv":  # the isotropic points (p = 0) keep their RCS from any side
        assert amp[0, 0] == 1.0 and amp[0, 1] == 1.0
    behind = np.array([-6.0, 1000.0, 3.0])
    assert s.aspect_factor(R, pts, behind, behind, np.arange(3))[0, 2] == 0.0


def test_the_rao_table_example_loads_and_interpolates(tmp_path):
    from shipsim.motion.rao import load_rao_table

    f = tmp_path / "rao.csv"
    f.write_text(_block("csv", 1))
    t = load_rao_table(f)
    h = t(np.array([1.0]), 0.0, 0.0)["heave"]
    assert abs(h[0]) == pytest.approx(0.80, rel=1e-9)
    assert math.degrees(np.angle(h[0])) == pytest.approx(-15.0, abs=1e-9)
    p = t(np.array([0.5]), math.pi, 0.0)["pitch"]
    assert abs(p[0]) == pytest.approx(0.030, rel=1e-9)


def test_the_mass_properties_example_is_read_by_shipsim_rao(tmp_path):
    from shipsim.cli import _rao_mass_properties

    f = tmp_path / "mp.yaml"
    f.write_text(_block("yaml", 1))
    args = argparse.Namespace(mass_properties=str(f), mass_kg=None, kg_m=None, gm_m=None, kxx_m=None, kyy_m=None,
                              kzz_m=None)
    mp = _rao_mass_properties(args)
    assert {k: v[0] for k, v in mp.items()} == {"mass": 381000.0, "kg": 2.62, "kxx": 2.6, "kyy": 10.7, "kzz": 10.9}


def test_the_readme_and_configuration_point_here():
    assert "docs/inputs.md" in (ROOT / "README.md").read_text()
