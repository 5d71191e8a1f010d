"""Gear phasing maths (gripcad.cad.gearing, pure numpy): a gear placed with meshing_angle_rad faces a gap with a
tooth on the line of centres, and follower_angle_rad keeps that true while the pair turns."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gripcad.cad.gearing import follower_angle_rad, meshing_angle_rad, tooth_phase


def _cyclic(a, b, period):
    """Distance of a and b on a circle of the given period."""
    d = np.mod(np.asarray(a) - b, period)
    return np.minimum(d, period - d)


def test_tooth_phase_marks_teeth_and_gaps():
    assert tooth_phase(20, 0.0, 0.0) == pytest.approx(0.0)
    assert tooth_phase(20, 0.0, math.pi / 20) == pytest.approx(0.5)
    assert tooth_phase(20, 0.1, 0.1 + 0.25 * 2 * math.pi / 20) == pytest.approx(0.25)
    assert _cyclic(tooth_phase(20, 2 * math.pi / 20, 0.0), 0.0, 1.0) < 1e-12  # one pitch on: a tooth again


@pytest.mark.parametrize("seed", range(5))
def test_meshing_phase_holds_over_rotation(seed):
    rng = np.random.default_rng(seed)
    za, zb = (int(z) for z in rng.integers(8, 60, size=2))
    beta = float(rng.uniform(-math.pi, math.pi))
    th_a0 = float(rng.uniform(-1.0, 1.0))
    th_b0 = meshing_angle_rad(za, th_a0, zb, beta)
    assert 0.0 <= th_b0 < 2 * math.pi / zb
    th_a = th_a0 + rng.uniform(-3.0, 3.0, size=50)
    th_b = follower_angle_rad(th_a, th_a0, th_b0, za, zb)
    total = tooth_phase(za, th_a, beta) + tooth_phase(zb, th_b, beta + math.pi)
    np.testing.assert_allclose(np.mod(total, 1.0), 0.5, atol=1e-9)
    # the pitch-point surface speeds agree: b turns the other way by za / zb
    np.testing.assert_allclose((th_b - th_b0) * zb, -(th_a - th_a0) * za, atol=1e-9)


def test_robotiq_numbers():
    # 41-tooth driver gear, 20-tooth pinion straight below it: a quarter-pitch phase; two 41-tooth gears side by
    # side: the right gear has a gap on the centre line (20.5 pitches to angle pi), so the left one, a tooth on
    # its +x axis, needs no offset
    assert meshing_angle_rad(41, 0.0, 20, -math.pi / 2) == pytest.approx(0.25 * 2 * math.pi / 20)
    assert _cyclic(meshing_angle_rad(41, 0.0, 41, math.pi), 0.0, 2 * math.pi / 41) < 1e-12
