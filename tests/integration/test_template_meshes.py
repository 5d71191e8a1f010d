"""The fast recipe meshes (manifold3d prisms) agree with the B-rep and with OCP's tessellation; a recipe that
disagrees with its solid is never used."""

from __future__ import annotations

import numpy as np

import gripcad.cad as gc
from gripcad.templates import load_template


def _bounds(m):
    return np.array([m.vertices.min(axis=0), m.vertices.max(axis=0)])


def test_recipe_meshes_match_the_brep_and_ocp_for_random_designs():
    tpl = load_template("robotiq_like")
    rng = np.random.default_rng(5)
    lo, hi = np.array(tpl.design_bounds("symmetric")).T
    used = 0
    checked = 0
    while checked < 6:
        p = tpl.params_from_vector(rng.uniform(lo, hi), "symmetric")
        res = tpl.build(p)
        if not res.ok:
            continue
        checked += 1
        for name, solid in res.solids.items():
            fast = gc.recipe_mesh(solid, name)
            if fast is None:
                continue
            used += 1
            ocp, _ = gc.tessellate_accurate(solid, tol_mm=0.05, ang_rad=0.3, name=name)
            v = gc.brep_volume_mm3(solid)
            assert abs(fast.volume_mm3 / v - 1) <= gc.VOLUME_REL_TOL, name
            assert abs(fast.volume_mm3 / ocp.volume_mm3 - 1) <= 1e-3, name
            np.testing.assert_allclose(_bounds(fast), _bounds(ocp), atol=0.06, err_msg=name)
            np.testing.assert_allclose(_bounds(fast), gc.brep_bounds_mm(solid), atol=gc.RECIPE_BOUNDS_TOL_MM)
    assert used >= 6 * 5  # links, follower, pad, base at least use the fast path


def test_a_recipe_that_disagrees_with_its_solid_falls_back_to_ocp():
    from gripcad.cad import shapes as sh

    link = sh.link((0.0, 0.0), (30.0, 10.0), width_mm=8.0, thickness_mm=5.0, hole_r_mm=1.8)
    good = gc.recipe_mesh(link, "l")
    assert good is not None
    real = link._gc_mesh
    link._gc_mesh = lambda: real().translate((0.0, 0.0, 1.0))  # same volume, wrong place
    assert gc.recipe_mesh(link, "l") is None
    mesh = gc.mesh_part(link, "l")
    np.testing.assert_allclose(_bounds(mesh), gc.brep_bounds_mm(link), atol=0.06)
    link2 = sh.link((0.0, 0.0), (30.0, 10.0), width_mm=8.0, thickness_mm=5.0, hole_r_mm=1.8)
    link2._gc_mesh = lambda: real().scale((1.0, 1.01, 1.0))  # 1 % too thick
    assert gc.recipe_mesh(link2, "l") is None


def test_meshes_do_not_depend_on_what_was_meshed_before():
    tpl = load_template("robotiq_like")
    p = tpl.PRESETS["baseline"]
    first = {n: m for n, m in gc.mesh_parts(tpl.build(p)).items()}
    other = tpl.params_from_vector([40.0, 45.0, 50.0], "symmetric")
    for fidelity in ("optimiser", "print"):
        gc.mesh_parts(tpl.build(other, fidelity=fidelity), fidelity)
    tpl._FIXED_CACHE.clear()
    gc._MESH_CACHE.clear()
    again = gc.mesh_parts(tpl.build(p))
    for n, m in first.items():
        np.testing.assert_array_equal(m.faces, again[n].faces, err_msg=n)
        np.testing.assert_array_equal(m.vertices, again[n].vertices, err_msg=n)
