"""Shared fixtures. The EGAD meshes come from GRIPCAD_EGAD_DIR; tests that need them FAIL (never skip)
when the variable is unset or the folder is incomplete, so a CI without data cannot go green."""

from __future__ import annotations

import os
from pathlib import Path

import pytest


@pytest.fixture(scope="session")
def egad_dir() -> Path:
    value = os.environ.get("GRIPCAD_EGAD_DIR")
    if not value:
        pytest.fail("GRIPCAD_EGAD_DIR is not set: point it at the EGAD eval meshes (see README)")
    path = Path(value)
    if not path.is_dir():
        pytest.fail(f"GRIPCAD_EGAD_DIR={path} is not a directory")
    objs = sorted(path.glob("*.obj"))
    if len(objs) < 49:
        pytest.fail(f"GRIPCAD_EGAD_DIR={path} holds {len(objs)} OBJ files, expected the 49 EGAD eval meshes")
    return path


@pytest.fixture(autouse=True)
def _isolated_cache(tmp_path_factory, monkeypatch):
    """Every test gets its own XDG cache so no test reads or writes the user's ~/.cache."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path_factory.mktemp("xdg-cache")))


def _random_rigid(rng, spread_mm: float):
    """A random proper rigid transform (4, 4): rotation from the QR of a Gaussian matrix (det fixed to +1),
    translation uniform in [-spread_mm, spread_mm]^3. Draws rng.normal(3x3) then rng.uniform(3)."""
    import numpy as np

    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    q[:, 0] *= np.sign(np.linalg.det(q))
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = q, rng.uniform(-spread_mm, spread_mm, 3)
    return T


@pytest.fixture
def random_rigid():
    """``random_rigid(rng, spread_mm)`` -> (4, 4) random proper rigid transform, for invariance tests."""
    return _random_rigid
