"""Interference engine on boxes with exact answers: overlap volume, containment (fcl #78), clearance,
rigid invariance; motion refinement bound; penalty monotonicity."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

from gripcad.errors import FailureReason
from gripcad.feasibility import motion
from gripcad.feasibility import penalty as pen
from gripcad.feasibility.interference import InterferenceEngine, PairSpec


def _box(*ext):
    b = trimesh.creation.box(ext)
    return b.vertices, b.faces


@pytest.fixture(scope="module")
def engine():
    parts = {"big": _box(10.0, 10.0, 10.0), "small": _box(2.0, 2.0, 2.0)}
    return InterferenceEngine(parts, [("a", "big"), ("b", "big"), ("s", "small")])


def _poses(xs_b, x_s=0.0):
    m = len(xs_b)
    P = np.tile(np.eye(4), (3, m, 1, 1))
    P[1, :, 0, 3] = xs_b
    P[2, :, 0, 3] = x_s
    return P


def test_overlap_volume_and_first_hit(engine):
    xs = np.array([20.0, 12.0, 10.0, 7.0, 4.0])
    r = engine.sweep(_poses(xs), (PairSpec(0, 1, True),), clearance_mm=3.0, volume_tol_mm3=0.5)
    assert r.max_volume_mm3[0] == pytest.approx(600.0, abs=1e-3)  # 6 x 10 x 10 overlap at x = 4
    assert r.first_hit[0] == 3  # touching faces (x = 10) are no interference
    assert r.worst_pose[0] == 4
    np.testing.assert_allclose(r.where_mm[0], (2.0, 0.0, 0.0), atol=1e-4)
    assert r.min_clearance_mm[0] == 0.0


def test_containment_is_caught_although_fcl_misses_it(engine):
    # the small box entirely inside the big one: no surface contact, fcl reports nothing
    r = engine.sweep(_poses([50.0]), (PairSpec(0, 2, False),), clearance_mm=0.0, volume_tol_mm3=0.5)
    assert r.max_volume_mm3[0] == pytest.approx(8.0, abs=1e-4)


def test_clearance_of_separate_parts(engine):
    r = engine.sweep(_poses([11.5, 10.7, 40.0]), (PairSpec(0, 1, True),), clearance_mm=2.0, volume_tol_mm3=0.5)
    assert r.max_volume_mm3[0] == 0.0
    assert r.min_clearance_mm[0] == pytest.approx(0.7, abs=1e-6)
    r2 = engine.sweep(_poses([40.0]), (PairSpec(0, 1, True),), clearance_mm=2.0, volume_tol_mm3=0.5)
    assert math.isinf(r2.min_clearance_mm[0])


def test_sweep_invariant_under_rigid_transform(engine, random_rigid):
    rng = np.random.default_rng(7)
    P = _poses(np.linspace(14.0, 3.0, 9), x_s=4.5)
    pairs = (PairSpec(0, 1, True), PairSpec(0, 2, True), PairSpec(1, 2, True))
    r0 = engine.sweep(P, pairs, clearance_mm=1.0, volume_tol_mm3=0.5)
    for _ in range(3):
        T = random_rigid(rng, 200)
        r1 = engine.sweep(np.einsum("ab,imbc->imac", T, P), pairs, clearance_mm=1.0, volume_tol_mm3=0.5)
        np.testing.assert_allclose(r1.max_volume_mm3, r0.max_volume_mm3, rtol=1e-4, atol=1e-3)
        np.testing.assert_array_equal(r1.first_hit, r0.first_hit)


def test_nan_poses_are_skipped(engine):
    P = _poses([4.0, 4.0])
    P[:, 0] = np.nan
    r = engine.sweep(P, (PairSpec(0, 1, True),), clearance_mm=1.0, volume_tol_mm3=0.5)
    assert r.first_hit[0] == 1


def test_refined_grid_bounds_every_point_step():
    # a 100 mm bar rotating about one end by 1 rad: its tip moves 100 mm
    corners = np.array([[[x, y, z] for x in (0.0, 100.0) for y in (-1.0, 1.0) for z in (-1.0, 1.0)]])

    def fn(q):
        c, s = np.cos(q), np.sin(q)
        T = np.tile(np.eye(4), (q.size, 1, 1))
        T[:, 0, 0], T[:, 0, 1], T[:, 1, 0], T[:, 1, 1] = c, -s, s, c
        return {"bar": T}

    for tol in (2.0, 0.5):
        q, P = motion.sample_mode(fn, corners, ("bar",), 0.0, 1.0, tol_mm=tol, n_coarse=8)
        step = motion.max_corner_step(corners, P)
        assert step.max() <= tol / 2 + 1e-9
        assert q[0] == 0.0 and q[-1] == 1.0 and np.all(np.diff(q) > 0)


def test_penalty_zero_iff_pass_and_monotone():
    vals = np.linspace(0.0, 3.0, 31)  # a wall thickness sweeping past the 1.2 mm limit
    pens = [pen.make_check("min_wall", v, 1.2, "mm", sense="min", reason=FailureReason.WALL_TOO_THIN).penalty
            for v in vals]
    assert all(np.diff(pens) <= 0)  # thicker is never worse
    assert all(p == 0 for p, v in zip(pens, vals, strict=True) if v >= 1.2)
    assert all(p >= 1 for p, v in zip(pens, vals, strict=True) if v < 1.2)
    c = pen.make_check("self_intersection", float("nan"), 0.5, "mm^3", sense="max",
                       reason=FailureReason.SELF_INTERSECTION)
    assert not c.passed and math.isfinite(c.penalty) and c.reason is FailureReason.SELF_INTERSECTION
    assert pen.make_check("part_clearance", math.inf, 0.2, "mm", sense="min",
                          reason=FailureReason.PART_CLEARANCE).passed


def test_relative_step_bounds_corner_motion_and_is_exact_for_a_turning_pin(random_rigid):
    from gripcad.feasibility.interference import relative_poses, relative_step

    rng = np.random.default_rng(2)
    half = np.array([[1.5, 1.5, 20.0]])  # a pin: 3 x 3 x 40 mm box
    ctr = np.array([[0.3, -0.2, 1.0]])
    corners = ctr[0] + np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * half[0]

    def corner_motion(R, t):
        return np.linalg.norm(corners @ R[0, 1].T + t[0, 1] - (corners @ R[0, 0].T + t[0, 0]), axis=1).max()

    Ta = np.tile(np.eye(4), (1, 2, 1, 1))
    for _ in range(5):
        Tb = np.stack([np.stack([random_rigid(rng, 200), random_rigid(rng, 200)])])
        Tb[0, 1, :3, 3] = Tb[0, 0, :3, 3] + rng.normal(size=3)
        Tb[0, 1, :3, :3] = Tb[0, 0, :3, :3] @ trimesh.transformations.rotation_matrix(
            rng.uniform(0.01, 0.3), rng.normal(size=3))[:3, :3]
        R, t = relative_poses(Ta, Tb)
        assert relative_step(R, t, ctr, half)[0, 0] >= corner_motion(R, t) - 1e-9
    # turning 0.5 rad about its own long axis: every corner moves 2 sin(0.25) * |(1.5, 1.5)|, not the length
    T0 = np.eye(4)
    T0[:3, 3] = -ctr[0]
    T1 = trimesh.transformations.rotation_matrix(0.5, [0, 0, 1]) @ T0
    R, t = relative_poses(Ta, np.stack([np.stack([T0, T1])]))
    exact = 2 * np.sin(0.25) * np.hypot(1.5, 1.5)
    assert relative_step(R, t, ctr, half)[0, 0] == pytest.approx(exact, rel=1e-9)
    assert corner_motion(R, t) == pytest.approx(exact, rel=1e-9)


def test_covered_states_are_not_tested_and_the_next_uncovered_one_is(engine):
    # b overlaps a by 1 mm along x (10 x 10 x 1 = 100 mm^3) and barely moves: thinning keeps the first and
    # last states only; with state 0 covered by another sweep the first uncovered state must be tested
    m = 9
    P = _poses(np.linspace(9.0, 9.0 + 1e-3, m))
    pairs = (PairSpec(0, 1, clearance=False),)
    kw = dict(clearance_mm=0.2, volume_tol_mm3=0.5, motion_tol_mm=1.0)
    plain = engine.sweep(P, pairs, **kw)
    assert plain.n_fcl == 2 and plain.first_hit[0] == 0
    cov = np.zeros((1, m), dtype=bool)
    cov[0, 0] = True
    part = engine.sweep(P, pairs, covered=cov, **kw)
    assert part.n_fcl == 2 and part.first_hit[0] == 1
    assert part.max_volume_mm3[0] == pytest.approx(plain.max_volume_mm3[0], rel=1e-3)
    everything = engine.sweep(P, pairs, covered=np.ones((1, m), dtype=bool), **kw)
    assert everything.n_fcl == 0 and everything.first_hit[0] == -1


def test_relmotion_kernel_matches_the_numpy_relative_poses_and_steps(random_rigid):
    """The sweep's numba kernel gives relative_poses + relative_step of the gathered pairs: rotations and
    translations to 1e-12, steps to the rounding of arccos near 1 (1e-6 mm), NaN for unreachable states."""
    from gripcad.feasibility.interference import relative_poses, relative_step
    from gripcad.feasibility.relmotion import relative_motion

    rng = np.random.default_rng(5)
    n_inst, m = 5, 40
    poses = np.empty((n_inst, m, 4, 4))
    for i in range(n_inst):
        base = random_rigid(rng, 200)
        for k in range(m):  # smooth motion: a turn about a random axis plus a drift
            T = trimesh.transformations.rotation_matrix(0.02 * k * (i + 1), rng.normal(size=3) if k == 0 else
                                                        [1, i, 2])
            T[:3, 3] = 0.5 * k * np.array([1.0, -i, 0.3])
            poses[i, k] = base @ T
    poses[:, 7] = np.nan  # an unreachable state
    ia, ib = np.triu_indices(n_inst, 1)
    ctr = rng.normal(size=(ia.size, 3)) * 10
    half = rng.uniform(0.5, 30, size=(ia.size, 3))
    half[0, :2] = 0.0  # a pin's axis segment
    R0, t0 = relative_poses(poses[ia], poses[ib])
    s0 = relative_step(R0, t0, ctr, half)
    R1, t1, s1 = relative_motion(poses, ia, ib, ctr, half)
    np.testing.assert_allclose(R1, R0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(t1, t0, rtol=0, atol=1e-9)
    assert np.array_equal(np.isnan(s1), np.isnan(s0)) and np.isnan(s1[:, 6:8]).all()
    np.testing.assert_allclose(s1, s0, rtol=1e-9, atol=1e-6)
    assert relative_motion(poses, ia, ib, ctr, None)[2] is None


def test_box_overlap_kernel_matches_box_gap_both_ways(random_rigid):
    """The sweep's numba box test gives the verdicts of interference._box_gap a-in-b and b-in-a, including
    containment, on random boxes at random rigid placements (some nested, some near the margin)."""
    from gripcad.feasibility.interference import _box_gap
    from gripcad.feasibility.relmotion import box_overlap, relative_motion

    rng = np.random.default_rng(9)
    n_inst, m = 6, 30
    lo = -rng.uniform(1, 30, size=(n_inst, 3))
    hi = rng.uniform(1, 30, size=(n_inst, 3))
    lo[0], hi[0] = -40.0, 40.0
    lo[1], hi[1] = lo[0] + 5, hi[0] - 5  # box 1 nests inside box 0 when they sit together
    sel = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)])  # (8, 3) lo/hi per axis
    corners = np.where(sel[None] == 0, lo[:, None, :], hi[:, None, :])  # (I, 8, 3)
    poses = np.empty((n_inst, m, 4, 4))
    for i in range(n_inst):
        for k in range(m):
            poses[i, k] = random_rigid(rng, 200)
            poses[i, k, :3, 3] *= 0.15
    poses[1] = poses[0]
    ia, ib = np.triu_indices(n_inst, 1)
    R_, t_, _ = relative_motion(poses, ia, ib, np.zeros((ia.size, 3)), None)
    pi, ki = np.nonzero(np.ones(R_.shape[:2], dtype=bool))
    mg = rng.choice([0.0, 0.2, 5.0], size=pi.size)
    R, t, Ai, Bi = R_[pi, ki], t_[pi, ki], ia[pi], ib[pi]
    g_ab, in_ab = _box_gap(lo[Ai], hi[Ai], corners[Bi], R, t)
    RT = np.swapaxes(R, -1, -2)
    g_ba, in_ba = _box_gap(lo[Bi], hi[Bi], corners[Ai], RT, -(RT @ t[..., None])[..., 0])
    ok, inside = box_overlap(lo, hi, corners, R_, t_, ia, ib, pi, ki, mg)
    want = np.all(g_ab <= mg[:, None], axis=1) & np.all(g_ba <= mg[:, None], axis=1)
    assert np.array_equal(ok, want) and 0 < want.sum() < want.size
    assert np.array_equal(inside, in_ab | in_ba) and inside.any()
