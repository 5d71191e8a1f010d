"""Solid facts of a triangle mesh: shells, voids, orientation, volume, centre of mass, Euler, genus.

Volume and centre of mass come from the divergence theorem over every face, summed over all shells with
their signs, so internal voids (inward-facing shells, as in EGAD A3) are subtracted exactly. A shell whose
orientation contradicts its nesting depth (an inside-out body, or a void facing outwards) is flipped, with
a warning. Meshes with non-manifold edges but no open edge (EGAD B4, B5, C5, D4) still bound a volume, so
the integral stays exact; they are reported not watertight and get a warning, never an error.

Fallback for a mesh with open edges that hole filling cannot close: the volume is the convex hull's and
the centre of mass is the area-weighted surface centroid (``volume_method``/``com_method`` say so).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gripcad.errors import DataError
from gripcad.objects.defaults import MIN_VOLUME_RATIO, SHEET_VOLUME_RATIO


@dataclass(frozen=True)
class SolidFacts:
    """Facts of one mesh, in the frame and units (mm) of the vertices it was computed on."""

    volume_mm3: float
    com_mm: np.ndarray  # (3,) float64 mm
    area_mm2: float
    watertight: bool  # every edge shared by exactly two faces (trimesh's definition)
    winding_consistent: bool
    n_shells: int  # connected face components
    n_voids: int  # shells nested at odd depth (cavities)
    n_bodies: int  # shells at depth 0 (separate pieces)
    n_sheets: int  # zero-volume shells (e.g. a double-sided fin on a non-manifold edge, EGAD B4)
    n_open_edges: int
    n_nonmanifold_edges: int  # edges shared by more than two faces
    euler: int  # V - E + F
    genus: int | None  # total genus sum over shells, only for a watertight mesh
    volume_method: str  # "signed_integral" | "convex_hull"
    com_method: str  # "volume" | "surface_centroid"


def _shell_integrals(v: np.ndarray, f: np.ndarray, labels: np.ndarray, n: int, ref: np.ndarray):
    """Signed volume (n,) mm^3 and first moment (n, 3) mm^4 of each shell, about point ``ref``."""
    a, b, c = (v[f[:, k]] - ref for k in range(3))
    vol = np.einsum("ij,ij->i", a, np.cross(b, c)) / 6.0
    mom = vol[:, None] * (a + b + c) / 4.0
    vols = np.bincount(labels, weights=vol, minlength=n)
    moms = np.stack([np.bincount(labels, weights=mom[:, k], minlength=n) for k in range(3)], axis=1)
    return vols, moms


def _depths(mesh, labels: np.ndarray, n: int) -> np.ndarray:
    """Nesting depth of each shell: how many other closed shells contain one of its vertices."""
    import trimesh

    if n == 1:
        return np.zeros(1, dtype=int)
    depth = np.zeros(n, dtype=int)
    v, f = mesh.vertices, mesh.faces
    first = np.zeros(n, dtype=np.int64)
    first[labels[::-1]] = np.arange(len(labels))[::-1]  # first face of each shell
    probe = v[f[first]].mean(axis=1)  # (n, 3) a face centroid per shell: off any vertex/edge it may share
    lo = np.full((n, 3), np.inf)
    hi = np.full((n, 3), -np.inf)
    fv = v[f]  # (m, 3, 3)
    np.minimum.at(lo, labels, fv.min(axis=1))
    np.maximum.at(hi, labels, fv.max(axis=1))
    for j in range(n):
        inside_box = np.all((probe > lo[j]) & (probe < hi[j]), axis=1)
        inside_box[j] = False
        if not inside_box.any():
            continue
        shell = trimesh.Trimesh(v, f[labels == j], process=False)
        shell.remove_unreferenced_vertices()
        idx = np.flatnonzero(inside_box)
        depth[idx] += shell.contains(probe[idx]).astype(int)
    return depth


def solid_facts(mesh) -> tuple[object, SolidFacts, tuple[str, ...]]:
    """Analyse (and if needed re-orient or hole-fill) ``mesh``; returns (mesh, facts, warnings).

    ``mesh`` : trimesh.Trimesh, merged vertices, mm. The returned mesh may be a repaired copy.
    Raises :class:`DataError` for a zero-volume (flat or degenerate) mesh.
    """
    import trimesh

    warnings: list[str] = []
    edges = np.sort(mesh.edges, axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    n_open, n_nonmanifold = int((counts == 1).sum()), int((counts > 2).sum())
    if n_open:
        filled = mesh.copy()
        trimesh.repair.fill_holes(filled)
        e2 = np.sort(filled.edges, axis=1)
        _, c2 = np.unique(e2, axis=0, return_counts=True)
        if not (c2 == 1).any():
            warnings.append(f"filled holes bounded by {n_open} open edges to close the surface")
            mesh, counts, n_open = filled, c2, 0
            n_nonmanifold = int((c2 > 2).sum())
    if n_nonmanifold:
        warnings.append(f"{n_nonmanifold} non-manifold edges (shared by more than two faces): not watertight; "
                        f"volume and centre of mass are still exact as no edge is open" if not n_open else
                        f"{n_nonmanifold} non-manifold edges (shared by more than two faces)")
    winding = bool(mesh.is_winding_consistent)
    if not winding:
        mesh = mesh.copy()
        trimesh.repair.fix_winding(mesh)
        warnings.append("face winding was inconsistent: re-wound faces consistently")
        winding = bool(mesh.is_winding_consistent)

    n_faces = len(mesh.faces)
    labels = trimesh.graph.connected_component_labels(mesh.face_adjacency, node_count=n_faces)
    n = int(labels.max()) + 1
    v = np.asarray(mesh.vertices, dtype=np.float64)
    ref = v.mean(axis=0)
    bbox_vol = float(np.prod(np.ptp(v, axis=0)))
    area = float(mesh.area)
    euler = int(mesh.euler_number)

    if n_open:
        warnings.append(f"{n_open} open edges that hole filling cannot close: not watertight; volume is the "
                        f"convex hull's and the centre of mass is the area-weighted surface centroid")
        hull_vol = float(mesh.convex_hull.volume)
        if hull_vol <= MIN_VOLUME_RATIO * max(bbox_vol, 1e-300) or hull_vol <= 0.0:
            raise DataError("the mesh is flat (zero volume): a graspable object needs a 3-D solid")
        com = (mesh.triangles_center * mesh.area_faces[:, None]).sum(axis=0) / area
        facts = SolidFacts(hull_vol, com, area, False, winding, n, 0, n, 0, n_open, n_nonmanifold, euler, None,
                           "convex_hull", "surface_centroid")
        return mesh, facts, tuple(warnings)

    depth = _depths(mesh, labels, n) if n > 1 else np.zeros(1, dtype=int)
    vols, moms = _shell_integrals(v, mesh.faces, labels, n, ref)
    # a shell of (near) zero volume has no meaningful orientation: leave it as it is
    wrong = (((depth % 2 == 0) & (vols < 0)) | ((depth % 2 == 1) & (vols > 0))) & (
        np.abs(vols) > MIN_VOLUME_RATIO * bbox_vol)
    if wrong.any():
        f = mesh.faces.copy()
        flip = wrong[labels]
        f[flip] = f[flip][:, ::-1]
        mesh = trimesh.Trimesh(v, f, process=False)
        vols = np.where(wrong, -vols, vols)
        moms = np.where(wrong[:, None], -moms, moms)
        warnings.append(f"re-oriented {int(wrong.sum())} inside-out shell(s) so that normals face out of the solid")
    volume = float(vols.sum())
    if not volume > MIN_VOLUME_RATIO * bbox_vol:
        raise DataError(f"the mesh encloses zero volume ({volume:.3g} mm^3): it is flat or degenerate, not a solid")
    com = moms.sum(axis=0) / volume + ref
    sheet = np.abs(vols) <= SHEET_VOLUME_RATIO * bbox_vol
    n_sheets = int(sheet.sum())
    n_voids = int(((depth % 2 == 1) & ~sheet).sum())
    n_bodies = int(((depth == 0) & ~sheet).sum())
    if n > 1:
        sheets = f", {n_sheets} zero-volume sheet(s)" if n_sheets else ""
        warnings.append(f"{n} shells: {n_bodies} bod{'y' if n_bodies == 1 else 'ies'}, {n_voids} internal void(s)"
                        f"{sheets} (volume and centre of mass subtract the voids; separate bodies move as one "
                        f"rigid object)")
    watertight = n_nonmanifold == 0
    genus = (2 * n - euler) // 2 if watertight and (2 * n - euler) % 2 == 0 else None
    facts = SolidFacts(volume, com, area, watertight, winding, n, n_voids, n_bodies, n_sheets, 0, n_nonmanifold,
                       euler, genus, "signed_integral", "volume")
    return mesh, facts, tuple(warnings)
