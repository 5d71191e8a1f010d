"""Per-part feasibility measures on meshes with known answers: validity, wall thickness, flat face, bed fit."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from gripcad.feasibility import printability as pr
from gripcad.feasibility import validity as va


def test_box_is_valid_and_volume_exact():
    b = trimesh.creation.box((20.0, 10.0, 4.0))
    mv = va.mesh_validity(b.vertices, b.faces)
    assert mv.ok and mv.problems() == []
    assert mv.signed_volume_mm3 == pytest.approx(800.0, abs=1e-9)


def test_open_flipped_and_inconsistent_meshes_are_invalid():
    b = trimesh.creation.box((10.0, 10.0, 10.0))
    open_ = va.mesh_validity(b.vertices, b.faces[:-1])
    assert not open_.watertight and not open_.ok and "manifold3d" in " ".join(open_.problems())
    flipped = va.mesh_validity(b.vertices, b.faces[:, ::-1])
    assert flipped.watertight and flipped.oriented and not flipped.outward and not flipped.ok
    f = b.faces.copy()
    f[0] = f[0][::-1]
    mixed = va.mesh_validity(b.vertices, f)
    assert mixed.watertight and not mixed.oriented and not mixed.ok


@pytest.mark.parametrize("t", [0.5, 1.2, 3.0])
def test_plate_wall_thickness_is_its_thickness(t):
    b = trimesh.creation.box((30.0, 12.0, t))
    w = pr.wall_thickness(b.vertices, b.faces)
    assert w.min_wall_mm == pytest.approx(t, abs=1e-3)


def test_thin_ring_round_a_hole_is_measured():
    # a 10 mm block with a 9.2 mm bore: the wall either side of the bore is 0.4 mm
    import manifold3d

    block = manifold3d.Manifold.cube([10.0, 10.0, 10.0], True)
    bore = manifold3d.Manifold.cylinder(20.0, 4.6, 4.6, 64, True)
    mesh = (block - bore).to_mesh()
    v, f = np.asarray(mesh.vert_properties[:, :3], np.float64), np.asarray(mesh.tri_verts, np.int64)
    w = pr.wall_thickness(v, f, min_area_mm2=0.5)
    assert 0.38 < w.min_wall_mm < 0.45


def test_wall_and_flat_face_invariant_under_rigid_transform(random_rigid):
    rng = np.random.default_rng(3)
    b = trimesh.creation.box((40.0, 8.0, 2.0))
    w0, f0 = pr.wall_thickness(b.vertices, b.faces), pr.flat_face(b.vertices, b.faces)
    for _ in range(3):
        T = random_rigid(rng, 100)
        v = b.vertices @ T[:3, :3].T + T[:3, 3]
        w1, f1 = pr.wall_thickness(v, b.faces), pr.flat_face(v, b.faces)
        assert w1.min_wall_mm == pytest.approx(w0.min_wall_mm, abs=1e-3)
        assert f1.area_mm2 == pytest.approx(f0.area_mm2, rel=1e-6)
        np.testing.assert_allclose(f1.footprint_mm, f0.footprint_mm, atol=1e-6)


def test_flat_face_of_box_and_sphere():
    b = trimesh.creation.box((30.0, 20.0, 5.0))
    ff = pr.flat_face(b.vertices, b.faces)
    assert ff.area_mm2 == pytest.approx(600.0)
    assert abs(ff.normal[2]) == pytest.approx(1.0)
    np.testing.assert_allclose(ff.footprint_mm, (30.0, 20.0, 5.0), atol=1e-9)
    s = trimesh.creation.icosphere(subdivisions=3, radius=10.0)
    assert pr.flat_face(s.vertices, s.faces).area_mm2 < 5.0  # one facet of a sphere is no face to lie on


def test_bed_overshoot():
    assert pr.bed_overshoot_mm((200.0, 100.0, 50.0), (250.0, 210.0, 210.0)) == pytest.approx(-50.0)
    assert pr.bed_overshoot_mm((260.0, 100.0, 50.0), (250.0, 210.0, 210.0)) == pytest.approx(10.0)
    assert pr.bed_overshoot_mm((100.0, 100.0, 230.0), (210.0, 250.0, 210.0)) == pytest.approx(20.0)
    # a long thin part is measured diagonally-free: rotating calipers give the true 2-D extent
    b = trimesh.creation.box((240.0, 10.0, 10.0))
    T = trimesh.transformations.rotation_matrix(0.7, [0, 0, 1])
    b.apply_transform(T)
    ff = pr.flat_face(b.vertices, b.faces)
    assert ff.footprint_mm[0] == pytest.approx(240.0, abs=1e-6)


def test_manifold_acceptance_agrees_with_the_edge_census():
    b = trimesh.creation.box((10.0, 10.0, 10.0))
    for faces in (b.faces, b.faces[:-1], np.vstack([b.faces, b.faces[:1]])):
        census = va.edge_topology(faces)
        accepted = va.manifold_of(b.vertices, faces).status().name == "NoError"
        assert accepted == (census == (True, True))


def _ring_mesh():
    import manifold3d

    block = manifold3d.Manifold.cube([10.0, 10.0, 10.0], True)
    bore = manifold3d.Manifold.cylinder(20.0, 4.6, 4.6, 64, True)
    mesh = (block - bore).to_mesh()
    return np.asarray(mesh.vert_properties[:, :3], np.float64), np.asarray(mesh.tri_verts, np.int64)


@pytest.mark.parametrize("which", ["ring", "sphere", "box_with_sliver_and_spare_vertex"])
def test_first_hits_is_trimesh_embree_intersects_id_bit_for_bit(which, random_rigid):
    rng = np.random.default_rng(7)
    if which == "ring":
        v, f = _ring_mesh()
    elif which == "sphere":
        s = trimesh.creation.icosphere(3, radius=17.0)
        v, f = s.vertices * [1.0, 0.4, 2.0] + [300.0, -40.0, 5.0], s.faces
    else:
        b = trimesh.creation.box((40.0, 3.0, 7.0))
        # an unreferenced far vertex (Embree's origin moves, trimesh's scale ignores it) and a zero-area face
        v = np.vstack([b.vertices, [[500.0, 500.0, 500.0]]])
        f = np.vstack([b.faces, [[0, 0, 1]]])
    v = v @ random_rigid(rng, 100)[:3, :3].T
    f = np.asarray(f, np.int64)
    area, normals, cent = pr._face_geometry(v, f)
    ok = area > 0
    # inward rays from the faces (the wall-thickness use), plus random rays that partly miss
    o = np.vstack([cent[ok] - normals[ok] * 1e-3, v.mean(0) + rng.normal(scale=30.0, size=(200, 3))])
    d = np.vstack([-normals[ok], rng.normal(size=(200, 3))])
    tri, ray, loc = trimesh.Trimesh(v, f, process=False).ray.intersects_id(
        o, d, multiple_hits=False, return_locations=True)
    ray2, loc2 = pr.first_hits(v, f, o, d)
    assert 0 < ray.size < len(o)
    assert np.array_equal(ray, ray2) and np.array_equal(loc, loc2) and loc.dtype == loc2.dtype
