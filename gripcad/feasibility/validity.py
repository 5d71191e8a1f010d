"""Solid validity: B-rep valid (OCCT), and the tessellated mesh a watertight, consistently outward-oriented
2-manifold that manifold3d accepts (status NoError). Slicers get the mesh, so the mesh is what is judged."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class MeshValidity:
    """Validity facts of one part mesh."""

    watertight: bool  # every undirected edge used by exactly two faces
    oriented: bool  # every directed edge used once (neighbours agree on orientation)
    outward: bool  # signed volume > 0 (normals point out)
    manifold_status: str  # manifold3d Error name, "NoError" when accepted
    signed_volume_mm3: float

    @property
    def ok(self) -> bool:
        return self.watertight and self.oriented and self.outward and self.manifold_status == "NoError"

    def problems(self) -> list[str]:
        out = []
        if not self.watertight:
            out.append("not watertight")
        if not self.oriented:
            out.append("inconsistent orientation")
        if not self.outward:
            out.append("inward normals")
        if self.manifold_status != "NoError":
            out.append(f"manifold3d {self.manifold_status}")
        return out


def signed_volume(vertices: np.ndarray, faces: np.ndarray) -> float:
    """Signed volume (mm^3) of a closed triangle mesh; positive for outward normals.

    vertices : (n, 3) float64 mm; faces : (m, 3) int.
    """
    v = vertices[faces]
    return float(np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])).sum() / 6.0)


def edge_topology(faces: np.ndarray) -> tuple[bool, bool]:
    """(watertight, consistently oriented) of a triangle mesh, vectorised over its 3m directed edges."""
    f = np.asarray(faces, dtype=np.int64)
    if f.size == 0:
        return False, False
    directed = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    n = int(f.max()) + 1
    key_dir = directed[:, 0] * n + directed[:, 1]
    und = np.sort(directed, axis=1)
    key_und = und[:, 0] * n + und[:, 1]
    _, counts = np.unique(key_und, return_counts=True)
    watertight = bool(np.all(counts == 2))
    oriented = bool(np.unique(key_dir).size == key_dir.size)
    return watertight, oriented


def manifold_of(vertices: np.ndarray, faces: np.ndarray):
    """A manifold3d.Manifold of the mesh (float32 positions, uint32 triangles); check ``.status()``."""
    import manifold3d

    mesh = manifold3d.Mesh(vert_properties=np.ascontiguousarray(vertices, dtype=np.float32),
                           tri_verts=np.ascontiguousarray(faces, dtype=np.uint32))
    return manifold3d.Manifold(mesh)


def mesh_validity(vertices: np.ndarray, faces: np.ndarray, manifold=None) -> MeshValidity:
    """Validity of one part mesh. ``manifold``: an already built manifold3d object of it (else built here)."""
    vol = signed_volume(np.asarray(vertices, dtype=np.float64), faces)
    m = manifold if manifold is not None else manifold_of(vertices, faces)
    status = m.status().name
    if status == "NoError":
        # manifold3d accepts only closed, consistently oriented 2-manifolds: the edge census would agree
        return MeshValidity(True, True, vol > 0.0, status, vol)
    watertight, oriented = edge_topology(faces)  # say what is wrong
    return MeshValidity(watertight, oriented, vol > 0.0, status, vol)


def brep_valid(shape) -> bool:
    """True when the CAD kernel says the B-rep is valid (``cadquery.Shape.isValid()``); None shape -> False."""
    if shape is None:
        return False
    try:
        return bool(shape.isValid())
    except Exception:  # noqa: BLE001 - the kernel failing to answer means "not valid", a value not an error
        return False
