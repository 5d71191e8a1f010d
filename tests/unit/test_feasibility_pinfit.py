"""Mesh-measured pin clearance (gripcad.feasibility.pinfit): the exact faceted gap of a pin in a polygonal
hole, agreement with fcl's mesh distance, rigid invariance, the chord allowance formula, the clipped
axis-to-triangle distance against dense sampling, and the motion proof that lets a sweep skip a pin pair."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

from gripcad.feasibility import pinfit


def _fit(pin, hole, Tp=None, Th=None):
    Tp = np.eye(4) if Tp is None else Tp
    Th = np.eye(4) if Th is None else Th
    return pinfit.measure("pin", "hole", pin.vertices, hole.vertices, hole.faces, Tp, Th, lin_mm=0.2,
                          ang_rad=0.5, declared_mm=0.3)


HOLE = trimesh.creation.annulus(r_min=1.9, r_max=5.0, height=6.0, sections=24)
PIN = trimesh.creation.cylinder(radius=1.6, height=10.0, sections=40)


def test_gap_of_a_centred_pin_is_the_facet_radius_minus_the_pin_radius():
    fit, pf = _fit(PIN, HOLE)
    assert pf.r_pin == pytest.approx(1.6, abs=1e-9) and pf.half_len == pytest.approx(5.0)
    # the hole's flat facets sit at R cos(pi / n) from the axis: the mesh under-reads R - r by the sagitta
    assert fit.gap_mm == pytest.approx(1.9 * math.cos(math.pi / 24) - 1.6, abs=1e-9)
    assert fit.gap_ext_mm == pytest.approx(fit.gap_mm, abs=1e-12)


def test_chord_allowance_is_the_sagitta_capped_by_the_deflection():
    assert pinfit.chord_allowance_mm(2.0, 0.2, 0.5) == pytest.approx(2.0 * (1 - math.cos(0.25)))
    assert pinfit.chord_allowance_mm(50.0, 0.2, 0.5) == pytest.approx(0.2)
    fit, _ = _fit(PIN, HOLE)
    r_hi = 1.6 + fit.gap_mm + 0.2
    assert fit.chord_mm == pytest.approx(r_hi * (1 - math.cos(0.25)))
    # the allowance covers this hole's real sagitta (24 sections = 0.26 rad steps, finer than 0.5 rad)
    assert fit.gap_mm + fit.chord_mm >= 1.9 - 1.6


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_gap_is_invariant_to_a_rigid_transform_of_both_parts(seed, random_rigid):
    rng = np.random.default_rng(seed)
    off = np.eye(4)
    off[:3, 3] = [0.13, -0.05, 0.0]  # an off-centre pin, so the answer depends on the relative placement
    base, _ = _fit(PIN, HOLE, Tp=off)
    T = random_rigid(rng, 200)
    moved, _ = _fit(PIN, HOLE, Tp=T @ off, Th=T)
    assert moved.gap_mm == pytest.approx(base.gap_mm, abs=1e-9)
    assert np.allclose(moved.where_mm, T[:3, :3] @ np.array(base.where_mm) + T[:3, 3], atol=1e-7)


@pytest.mark.parametrize("dx", [0.0, 0.1, 0.2])
def test_gap_bounds_the_fcl_mesh_distance(dx):
    import fcl

    def obj(m, T):
        bvh = fcl.BVHModel()
        bvh.beginModel(len(m.vertices), len(m.faces))
        bvh.addSubModel(np.asarray(m.vertices, dtype=np.float64), np.asarray(m.faces, dtype=np.int32))
        bvh.endModel()
        return fcl.CollisionObject(bvh, fcl.Transform(T[:3, :3], T[:3, 3]))

    Tp = np.eye(4)
    Tp[0, 3] = dx
    fit, _ = _fit(PIN, HOLE, Tp=Tp)
    d = fcl.distance(obj(PIN, Tp), obj(HOLE, np.eye(4)), fcl.DistanceRequest(), fcl.DistanceResult())
    pin_sagitta = 1.6 * (1 - math.cos(math.pi / 40))
    # a lower bound of the mesh distance (the pin's bounding cylinder), tight to the pin's own sagitta
    assert fit.gap_mm <= d + 1e-9 and d <= fit.gap_mm + pin_sagitta + 1e-9
    assert fit.gap_mm == pytest.approx(1.9 * math.cos(math.pi / 24) - 1.6 - dx, abs=dx / 10 + 1e-9)


def test_a_pin_through_solid_material_has_the_negative_pin_radius():
    block = trimesh.creation.box((10.0, 10.0, 4.0))
    fit, _ = _fit(PIN, block)
    assert fit.gap_mm == pytest.approx(-1.6, abs=1e-9)


@pytest.mark.parametrize("shift", [0.0, 3.5])  # 0: the axis pierces some triangle; 3.5: it pierces none
def test_axis_distance_matches_dense_sampling_of_clipped_triangles(shift):
    rng = np.random.default_rng(5)
    tri = rng.uniform(-3, 3, size=(60, 3, 3)) + np.array([shift, 0.0, 0.0])
    z0, z1 = -1.0, 0.5
    d, pt = pinfit.axis_distance(tri, z0, z1)
    # dense barycentric samples of each triangle, kept inside the slab
    u = rng.uniform(size=(20000, 2))
    u = np.where(u.sum(1, keepdims=True) > 1, 1 - u, u)
    w = np.column_stack([1 - u.sum(1), u])
    pts = np.einsum("sk,tkc->tsc", w, tri).reshape(-1, 3)
    pts = pts[(pts[:, 2] >= z0) & (pts[:, 2] <= z1)]
    sampled = np.hypot(pts[:, 0], pts[:, 1]).min()
    assert d <= sampled + 1e-12 and d >= sampled - 0.05
    assert (d == 0.0) == (shift == 0.0)
    assert z0 - 1e-9 <= pt[2] <= z1 + 1e-9 and np.hypot(pt[0], pt[1]) == pytest.approx(d, abs=1e-9)


def test_motion_proof_holds_for_a_spinning_pin_and_not_for_a_wandering_one():
    fit, pf = _fit(PIN, HOLE)
    m = 9
    spin = np.tile(np.eye(4), (m, 1, 1))
    a = np.linspace(0, 2.0, m)
    spin[:, 0, 0], spin[:, 0, 1], spin[:, 1, 0], spin[:, 1, 1] = np.cos(a), -np.sin(a), np.sin(a), np.cos(a)
    still = np.tile(np.eye(4), (m, 1, 1))
    drift = pinfit.axis_drift_mm(pf, spin, still, np.eye(4))
    assert drift < 1e-12 and pinfit.proves_clear(fit, drift)
    wander = spin.copy()
    wander[:, 0, 3] = np.linspace(0, 0.2, m)
    drift = pinfit.axis_drift_mm(pf, wander, still, np.eye(4))
    assert drift == pytest.approx(0.2) and not pinfit.proves_clear(fit, drift)


def test_sweep_skips_a_proven_pin_pair_and_finds_the_same_result():
    from gripcad.feasibility.interference import InterferenceEngine, PairSpec

    eng = InterferenceEngine({"hole": (np.asarray(HOLE.vertices), np.asarray(HOLE.faces)),
                              "pin": (np.asarray(PIN.vertices), np.asarray(PIN.faces))},
                             [("hole", "hole"), ("pin", "pin")])
    m = 7
    poses = np.tile(np.eye(4), (2, m, 1, 1))
    a = np.linspace(0, 1.5, m)
    poses[1, :, 0, 0], poses[1, :, 0, 1], poses[1, :, 1, 0], poses[1, :, 1, 1] = \
        np.cos(a), -np.sin(a), np.sin(a), np.cos(a)
    pairs = (PairSpec(0, 1, clearance=False, b_is_pin=True),)
    kw = dict(clearance_mm=0.2, volume_tol_mm3=0.5, motion_tol_mm=1.0)
    tested = eng.sweep(poses, pairs, **kw)
    proven = eng.sweep(poses, pairs, proven_clear=np.array([True]), **kw)
    assert tested.n_fcl > 0 and proven.n_fcl == 0
    assert tested.max_volume_mm3[0] == proven.max_volume_mm3[0] == 0.0
    assert tested.first_hit[0] == proven.first_hit[0] == -1
