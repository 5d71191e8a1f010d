"""The numba simplex of gripcad.grasp.lp equals HiGHS (metrics.gravity_resistance) on the gravity LP."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gripcad.grasp import lp
from gripcad.grasp.metrics import gravity_resistance


def _random_sets(rng, n_sets):
    sets = []
    for _ in range(n_sets):
        k = int(rng.integers(1, 9))
        d = rng.normal(size=(k, 3))
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        pts = 30.0 * d  # on a sphere of radius 30 mm
        nrm = -d + 0.6 * rng.normal(size=(k, 3))  # roughly inward, some far off
        nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
        if rng.random() < 0.2:  # degenerate: all contacts in one plane, all normals equal
            pts[:, 2] = 5.0
            nrm[:] = nrm[0]
        sets.append((pts, nrm))
    return sets


def _batch(sets, **kw):
    off = np.concatenate([[0], np.cumsum([len(p) for p, _ in sets])])
    return lp.gravity_batch(np.vstack([p for p, _ in sets]), np.vstack([n for _, n in sets]), off,
                            kw.pop("com", np.zeros(3)), **kw)


@pytest.mark.parametrize("gamma_mm", [0.0, 2.0])
@pytest.mark.parametrize("mu", [0.3, 0.8])
def test_simplex_equals_highs_on_random_contact_sets(gamma_mm, mu):
    rng = np.random.default_rng(11)
    sets = _random_sets(rng, 150)
    com = np.array([1.0, -2.0, 0.5])
    grav = (0.3, -1.0, -9.7)
    ours = _batch(sets, com=com, mass_kg=0.3, mu=mu, gamma_mm=gamma_mm, n_edges=8, gravity=grav)
    ref = np.array([gravity_resistance(p, n, com, mass_kg=0.3, mu=mu, gamma_mm=gamma_mm, n_edges=8, gravity=grav)
                    for p, n in sets])
    fin = np.isfinite(ref)
    assert 10 <= fin.sum() <= len(sets) - 10  # both feasible and infeasible sets are exercised
    assert np.array_equal(np.isfinite(ours), fin)
    assert np.allclose(ours[fin], ref[fin], rtol=1e-8, atol=0)


def test_simplex_analytic_cases():
    mg = 0.25 * 9.80665
    # one contact pushing straight up under the COM: f_n = m g
    up = _batch([(np.array([[0.0, 0, -20]]), np.array([[0.0, 0, 1]]))], mass_kg=0.25, mu=0.5, gamma_mm=2.0,
                n_edges=8)
    assert up[0] == pytest.approx(mg, rel=1e-12)
    # antipodal horizontal pair through the COM, mu = 0.5, 8 edges: each edge lifts mu per unit normal force
    pair = (np.array([[-20.0, 0, 0], [20.0, 0, 0]]), np.array([[1.0, 0, 0], [-1.0, 0, 0]]))
    v = _batch([pair], mass_kg=0.25, mu=0.5, gamma_mm=0.0, n_edges=8)
    assert v[0] == pytest.approx(mg / 0.5, rel=1e-10)
    # a contact pushing down cannot hold; an empty set cannot hold
    down = (np.array([[0.0, 0, 20]]), np.array([[0.0, 0, -1]]))
    empty = (np.zeros((0, 3)), np.zeros((0, 3)))
    assert _batch([down, empty, pair], mass_kg=0.25, mu=0.5, gamma_mm=2.0, n_edges=8)[:2].tolist() == \
        [math.inf, math.inf]
    # doubling the mass doubles the value
    a, b = (_batch([pair], mass_kg=m, mu=0.5, gamma_mm=2.0, n_edges=8)[0] for m in (0.25, 0.5))
    assert b == pytest.approx(2 * a, rel=1e-12)
