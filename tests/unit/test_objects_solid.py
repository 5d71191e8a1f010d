"""Solid facts on meshes with known answers: voids, inside-out shells, holes, genus, rigid-motion invariance."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from gripcad.objects import load_object
from gripcad.objects.solid import solid_facts


def _box(extents, centre=(0.0, 0.0, 0.0), inward=False):
    b = trimesh.creation.box(extents=extents)
    b.apply_translation(centre)
    f = b.faces[:, ::-1] if inward else b.faces
    return trimesh.Trimesh(b.vertices, f, process=False)


def _concat(*meshes):
    return trimesh.util.concatenate(list(meshes))


def test_void_is_subtracted_exactly():
    outer = _box((40.0, 40.0, 40.0))
    void = _box((10.0, 10.0, 10.0), centre=(10.0, 0.0, 0.0), inward=True)
    mesh, f, warnings = solid_facts(_concat(outer, void))
    assert f.volume_mm3 == pytest.approx(64000.0 - 1000.0, abs=1e-6)
    # COM shifts away from the void: -(1000 * 10) / 63000 along x
    assert f.com_mm == pytest.approx([-10000.0 / 63000.0, 0.0, 0.0], abs=1e-9)
    assert (f.n_shells, f.n_voids, f.n_bodies) == (2, 1, 1)
    assert f.watertight and f.genus == 0 and f.euler == 4
    assert any("2 shells: 1 body, 1 internal void(s)" in w for w in warnings)


def test_outward_void_and_inside_out_body_are_reoriented():
    outer = _box((40.0, 40.0, 40.0), inward=True)
    void = _box((10.0, 10.0, 10.0), centre=(10.0, 0.0, 0.0))  # wrongly facing out
    mesh, f, warnings = solid_facts(_concat(outer, void))
    assert f.volume_mm3 == pytest.approx(63000.0, abs=1e-6)
    assert "re-oriented 2 inside-out shell(s) so that normals face out of the solid" in warnings
    assert mesh.volume == pytest.approx(63000.0, abs=1e-6)


def test_separate_bodies():
    a = _box((20.0, 20.0, 20.0), centre=(-30.0, 0.0, 0.0))
    b = _box((20.0, 20.0, 20.0), centre=(30.0, 0.0, 0.0))
    _, f, warnings = solid_facts(_concat(a, b))
    assert (f.n_shells, f.n_bodies, f.n_voids) == (2, 2, 0)
    assert f.volume_mm3 == pytest.approx(16000.0, abs=1e-6)
    assert f.com_mm == pytest.approx([0.0, 0.0, 0.0], abs=1e-9)


def test_zero_volume_sheet_is_neither_body_nor_void():
    fin = trimesh.Trimesh([[30.0, 0.0, 0.0], [40.0, 0.0, 0.0], [30.0, 10.0, 0.0]], [[0, 1, 2], [0, 2, 1]],
                          process=False)
    _, f, warnings = solid_facts(_concat(_box((20.0, 20.0, 20.0)), fin))
    assert (f.n_shells, f.n_bodies, f.n_voids, f.n_sheets) == (2, 1, 0, 1)
    assert f.volume_mm3 == pytest.approx(8000.0, abs=1e-6)
    assert any("1 zero-volume sheet(s)" in w for w in warnings)


def test_small_hole_is_filled_with_warning():
    b = trimesh.creation.box(extents=(40.0, 30.0, 20.0))
    mesh, f, warnings = solid_facts(trimesh.Trimesh(b.vertices, b.faces[2:], process=False))
    assert f.watertight and f.volume_mm3 == pytest.approx(24000.0, abs=1e-6)
    assert "filled holes bounded by 4 open edges to close the surface" in warnings


def test_open_mesh_falls_back_and_says_so():
    s = trimesh.creation.icosphere(subdivisions=3, radius=30.0)
    keep = s.triangles_center[:, 2] < 15.0  # a bowl: a large open rim
    bowl = trimesh.Trimesh(s.vertices, s.faces[keep], process=False)
    bowl.remove_unreferenced_vertices()
    _, f, warnings = solid_facts(bowl)
    assert not f.watertight and f.genus is None and f.n_open_edges == 48
    assert (f.volume_method, f.com_method) == ("convex_hull", "surface_centroid")
    assert f.volume_mm3 == pytest.approx(bowl.convex_hull.volume)
    assert any("hole filling cannot close" in w for w in warnings)


def test_torus_genus_one():
    _, f, _ = solid_facts(trimesh.creation.torus(major_radius=30.0, minor_radius=10.0))
    assert (f.euler, f.genus, f.n_shells) == (0, 1, 1)


def test_invariant_under_random_rigid_motion(tmp_path):
    rng = np.random.default_rng(7)
    base = _concat(_box((50.0, 30.0, 20.0)), _box((8.0, 8.0, 8.0), centre=(12.0, 3.0, 0.0), inward=True))
    p0 = tmp_path / "base.obj"
    base.export(p0)
    ref = load_object(p0)
    for i in range(3):
        T = trimesh.transformations.random_rotation_matrix(rng.random(3))
        T[:3, 3] = rng.uniform(-200.0, 200.0, 3)
        m = base.copy()
        m.apply_transform(T)
        p = tmp_path / f"moved{i}.obj"
        m.export(p)
        obj = load_object(p)
        assert obj.scale == pytest.approx(ref.scale, rel=1e-6)
        assert obj.volume_mm3 == pytest.approx(ref.volume_mm3, rel=1e-9)
        assert obj.area_mm2 == pytest.approx(ref.area_mm2, rel=1e-9)
        assert obj.obb_extents_mm == pytest.approx(ref.obb_extents_mm, rel=1e-6)
        assert (obj.n_shells, obj.n_voids, obj.genus) == (2, 1, 0)
        assert np.asarray(obj.source_com_mm) == pytest.approx(T[:3, :3] @ np.asarray(ref.source_com_mm) + T[:3, 3],
                                                             abs=1e-6)
        assert obj.mesh.center_mass == pytest.approx([0.0, 0.0, 0.0], abs=1e-6)
