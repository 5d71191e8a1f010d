"""Object library: the EGAD registry, fetch + cache, and loading any mesh as a :class:`GraspObject`.

``load_object("E1")`` resolves the file (``--egad-dir``, ``GRIPCAD_EGAD_DIR``, the XDG cache, else a
download), verifies its sha256, reads it, centres it on its centre of mass and scales it once (EGAD rule
at W = 85 mm by default). Importing this package is cheap: trimesh is imported only when a mesh is read.
"""

from __future__ import annotations

from gripcad.objects.grasp_object import GraspObject
from gripcad.objects.load import load_object
from gripcad.objects.registry import NAMES, closest_names, entries, entry

__all__ = ["GraspObject", "load_object", "NAMES", "entries", "entry", "closest_names"]
