"""Spinning-part proof (gripcad.feasibility.spin): lens areas with closed forms, the spin axis found from the
motion (and refused for a part that wanders), and the cylinder bound against manifold3d's exact overlap."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

from gripcad.feasibility import spin


def test_lens_area_closed_forms():
    assert spin.lens_area_mm2(10.0, 4.0, 6.0) == 0.0
    assert spin.lens_area_mm2(1.0, 2.0, 5.0) == pytest.approx(math.pi * 4.0)
    r = 3.0  # equal circles a radius apart: r^2 (2 pi / 3 - sqrt(3) / 2)
    assert spin.lens_area_mm2(r, r, r) == pytest.approx(r * r * (2 * math.pi / 3 - math.sqrt(3) / 2))


def _spinning(m, axis_point, angle_rate, drift=0.0):
    """(m, 4, 4) rotations about the world y axis through axis_point (optionally wandering along x)."""
    a = np.linspace(0.0, angle_rate, m)
    T = np.tile(np.eye(4), (m, 1, 1))
    T[:, 0, 0], T[:, 0, 2], T[:, 2, 0], T[:, 2, 2] = np.cos(a), np.sin(a), -np.sin(a), np.cos(a)
    T[:, :3, 3] = axis_point
    T[:, 0, 3] += np.linspace(0.0, drift, m)
    return T


def _disc(r, sections=48):
    d = trimesh.creation.cylinder(radius=r, height=6.0, sections=sections)
    d.apply_transform(trimesh.transformations.rotation_matrix(math.pi / 2, [1, 0, 0]))  # axis along y
    return d


def test_spin_axis_is_found_for_a_spinning_disc_and_refused_for_a_wandering_one():
    d = _disc(10.0)
    ax = spin.spin_axis(d.vertices, _spinning(9, [5.0, 1.0, 2.0], 2.0))
    assert ax is not None and abs(ax.direction[1]) == pytest.approx(1.0)
    assert ax.radius_mm == pytest.approx(10.0, abs=1e-9) and ax.s_hi - ax.s_lo == pytest.approx(6.0, abs=1e-9)
    assert np.allclose(ax.point, [5.0, 1.0, 2.0])
    assert spin.spin_axis(d.vertices, _spinning(9, [5.0, 1.0, 2.0], 2.0, drift=0.5)) is None


@pytest.mark.parametrize("gap", [0.0, -0.4, -2.0])  # tangent, slightly and deeply overlapping discs
def test_overlap_bound_holds_against_manifold_volumes(gap):
    from gripcad.feasibility.validity import manifold_of

    r1, r2 = 10.0, 6.0
    A, B = _disc(r1), _disc(r2)
    m = 7
    Ta = _spinning(m, [0.0, 0.0, 0.0], 1.3)
    Tb = _spinning(m, [r1 + r2 + gap, 0.0, 0.0], -1.3 * r1 / r2)
    bound = spin.overlap_bound_mm3(spin.spin_axis(A.vertices, Ta), spin.spin_axis(B.vertices, Tb))
    ma, mb = manifold_of(A.vertices, A.faces), manifold_of(B.vertices, B.faces)
    vols = [(ma.transform(np.ascontiguousarray(Ta[k, :3, :4])) ^ mb.transform(np.ascontiguousarray(Tb[k, :3, :4])))
            .volume() for k in range(m)]
    assert max(vols) <= bound + 1e-6
    if gap == 0.0:
        assert bound <= 1e-6  # tangent pitch discs: proven free of interference
    else:
        assert bound == pytest.approx(spin.lens_area_mm2(r1 + r2 + gap, r1, r2) * 6.0, rel=1e-6) and bound > 0.5


def test_axes_not_parallel_give_no_bound():
    d = _disc(5.0)
    a = spin.spin_axis(d.vertices, _spinning(5, [0.0, 0.0, 0.0], 1.0))
    b = spin.SpinAxis(np.zeros(3), np.array([1.0, 0.0, 0.0]), 5.0, -3.0, 3.0)
    assert spin.overlap_bound_mm3(a, b) == math.inf


def test_unreachable_states_are_ignored_by_the_proofs():
    from gripcad.feasibility import pinfit

    d = _disc(10.0)
    T = _spinning(9, [5.0, 1.0, 2.0], 2.0)
    T[3] = np.nan
    assert spin.spin_axis(d.vertices, T) is not None
    assert spin.spin_axis(d.vertices, np.full((4, 4, 4), np.nan)) is None
    pin = trimesh.creation.cylinder(radius=1.6, height=10.0, sections=24)  # axis along z
    a = np.linspace(0.0, 2.0, 9)
    Tp = np.tile(np.eye(4), (9, 1, 1))
    Tp[:, 0, 0], Tp[:, 0, 1], Tp[:, 1, 0], Tp[:, 1, 1] = np.cos(a), -np.sin(a), np.sin(a), np.cos(a)
    Tp[3] = np.nan
    pf = pinfit.pin_frame(pin.vertices)
    assert pinfit.axis_drift_mm(pf, Tp, np.tile(np.eye(4), (9, 1, 1)), np.eye(4)) < 1e-9
