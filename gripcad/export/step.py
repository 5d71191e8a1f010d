"""STEP files for CAD editing: one per part (in its part frame) and the assembly at the open pose.

Only this module (with gripcad.cad and the templates) touches cadquery/OCP, imported inside the functions.
STEP carries units: files are written in mm.
"""

from __future__ import annotations

import os
from collections.abc import Mapping

import numpy as np

from gripcad import atomic


def _location(T: np.ndarray):
    """cadquery Location from a 4x4 rigid transform (mm)."""
    import cadquery as cq
    from OCP.gp import gp_Trsf

    t = gp_Trsf()
    R, p = np.asarray(T[:3, :3], float), np.asarray(T[:3, 3], float)
    t.SetValues(R[0, 0], R[0, 1], R[0, 2], p[0], R[1, 0], R[1, 1], R[1, 2], p[1], R[2, 0], R[2, 1], R[2, 2], p[2])
    return cq.Location(t)


def write_part_step(path: str | os.PathLike, shape) -> None:
    """One solid (cadquery Shape) -> STEP (mm), atomically."""
    import cadquery as cq

    with atomic.atomic_path(path) as tmp:
        cq.exporters.export(cq.Workplane().add(shape), str(tmp), exportType="STEP")


def write_assembly_step(path: str | os.PathLike, solids: Mapping[str, object], placements) -> None:
    """The assembly: ``placements`` is a sequence of (instance name, part name, 4x4 pose part->gripper frame).

    Every instance becomes a named, located occurrence of its part's solid (shared geometry, like CAD).
    """
    import cadquery as cq

    assy = cq.Assembly(name="gripper")
    for inst, part, T in placements:
        assy.add(solids[part], name=inst.replace(".", "_"), loc=_location(T))
    with atomic.atomic_path(path) as tmp:
        assy.export(str(tmp), exportType="STEP")
