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
