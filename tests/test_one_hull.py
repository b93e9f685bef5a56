"""One hull, three models: a user's hull mesh (PLY, body frame, metres, waterline z = 0) is the Sionna target, the
physical-optics surface and the BEM hull of the RAOs, and the scene's hull is the BEM hull when no ship.hull_mesh
is given. Needs the rt and bem extras (the test extra installs both; outside CI a missing one skips)."""

import importlib.util
import os

import numpy as np
import pytest

from shipsim import config
from shipsim.motion import bem
from shipsim.motion.bem import solve as bem_solve  # the grid defaults and compute_raos are looked up there
from shipsim.pipeline import build
from shipsim.ship.hull import box, combine
from shipsim.ship.mesh import read_mesh, write_ply

pytestmark = pytest.mark.rt

if importlib.util.find_spec("capytaine") is None or importlib.util.find_spec("sionna") is None:
    if os.environ.get("CI"):
        raise RuntimeError("the one-hull test needs the rt and bem extras in CI")
    pytest.skip("needs Sionna RT and Capytaine", allow_module_level=True)


@pytest.fixture
def barge(tmp_path, monkeypatch):
    monkeypatch.setenv("SHIPSIM_CACHE_DIR", str(tmp_path / "cache"))
    # a coarse grid keeps the solve to seconds (the packaged table's grid is tested elsewhere)
    monkeypatch.setattr(bem_solve, "DEFAULT_OMEGA", np.array([0.2, 0.5, 0.8, 1.1, 1.4, 1.8, 2.4]))
    monkeypatch.setattr(bem_solve, "DEFAULT_HEADINGS_DEG", np.array([0.0, 45.0, 90.0, 135.0, 180.0]))
    path = tmp_path / "barge.ply"
    v, f = combine([box((-12.0, -4.0, -1.5), (12.0, 4.0, 2.0)), box((-10.0, -3.0, 2.0), (-6.0, 3.0, 5.0))])
    write_ply(path, v, f)
    return path


def test_user_hull_is_the_target_of_every_model(barge):
    base = {"ship": {"hull_mesh": str(barge), "speed_kn": 0.0}, "duration_s": 0.02, "sea": {"reflect": True},
            "motion": {"num_frequencies": 20}}
    v, f = read_mesh(barge)
    # BEM: the RAOs are solved on this hull (its hash is in the table's provenance)
    p = build.plan(config.validate({**base, "backend": "po"}))
    assert isinstance(p.rao, build.PendingBEM)
    with pytest.warns(RuntimeWarning):
        table = p.rao.table()
    prov = bem.read_provenance(table.source)
    assert prov["mesh_sha256"] == bem.mesh_sha256(v, f)
    # PO: the facets come from this hull
    po = build.build_backend(p)
    np.testing.assert_array_equal(po.vertices, v)
    # Sionna: the posed target is this hull
    ps = build.plan(config.validate({**base, "backend": "sionna"}))
    assert isinstance(ps.rao, type(table))  # the cache now holds it: no second solve
    sb = build.build_backend(ps)
    np.testing.assert_array_equal(sb._state.hull_body, v)  # the Sionna backend keeps its scene state private


def test_scene_hull_is_the_bem_hull(barge, tmp_path):
    """A user scene (scene:) whose meshes/lcu1610.ply is another hull: BEM takes that hull, as Sionna and PO do."""
    import shutil

    from shipsim.resources import scene_path

    scene = tmp_path / "myscene"
    (scene / "meshes").mkdir(parents=True)
    shutil.copy(scene_path(), scene / "landing_craft.xml")
    shutil.copy(scene_path().parent / "meshes" / "sea.ply", scene / "meshes" / "sea.ply")
    shutil.copy(barge, scene / "meshes" / "lcu1610.ply")
    p = build.plan(config.validate({"scene": str(scene / "landing_craft.xml"), "duration_s": 0.02}))
    assert isinstance(p.rao, build.PendingBEM) and p.rao.mesh == str(scene / "meshes" / "lcu1610.ply")
    # the packaged scene (or a byte-identical copy of its hull) keeps the packaged table: no solve
    shutil.copy(scene_path().parent / "meshes" / "lcu1610.ply", scene / "meshes" / "lcu1610.ply")
    p = build.plan(config.validate({"scene": str(scene / "landing_craft.xml"), "duration_s": 0.02}))
    assert p.rao is bem.default_table()
