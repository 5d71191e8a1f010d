"""Pairs of parts that only spin about fixed axes (meshing gears at optimiser fidelity are tangent pitch discs):
a bounding-cylinder proof that their intersection volume stays below the tolerance at every pose.

Per instance: of its three part-frame box axes through the box centre, take the one whose world image moves
least over the poses (D, the largest end-point displacement of a segment of length L along it; end points
bound the whole segment because displacement is affine along it). If D <= ``PROOF_EXT_MM`` the part spins about
that axis: every point p = a + rho v (a on the axis, |v| = 1 perpendicular to it, rho <= r, r the largest
vertex distance from the axis) lands within r + D of the reference axis line and within D + 2 r D / L of its
axial extent (the axis tilts by at most 2 D / L). So at every pose the part lies in the cylinder of radius
r + D over the widened extent.

For two such parts with parallel axes, the intersection of their meshes is inside the intersection of the two
cylinders: the lens of two circles (radii R1, R2, centre distance d) times the axial overlap h. When
lens_area * h <= the interference tolerance, no pose can show an overlap above it, and the pair needs no
narrow phase. Real gear teeth (print fidelity) overlap their partner's tip circle, the lens is large and the
pair is tested as usual; nothing is assumed about which parts are gears.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gripcad.feasibility.pinfit import PROOF_EXT_MM


@dataclass(frozen=True)
class SpinAxis:
    """A fixed world axis an instance spins about: ``point`` (3,) and unit ``direction`` (3,) mm at pose 0,
    bounding radius ``radius_mm`` and axial extent [``s_lo``, ``s_hi``] along ``direction`` from ``point``,
    both already widened by the drift."""

    point: np.ndarray
    direction: np.ndarray
    radius_mm: float
    s_lo: float
    s_hi: float


def spin_axis(vertices: np.ndarray, poses: np.ndarray) -> SpinAxis | None:
    """The fixed axis a part (vertices (n, 3) mm, part frame) spins about over the reachable poses among
    (m, 4, 4) (NaN states are skipped by the sweeps), or None."""
    v = np.asarray(vertices, dtype=np.float64)
    ok = np.all(np.isfinite(poses), axis=(1, 2))
    if not np.any(ok) or v.size == 0:
        return None
    poses = poses[ok]  # unreachable (NaN) states are never tested, so the proof need not cover them
    lo, hi = v.min(axis=0), v.max(axis=0)
    c = 0.5 * (lo + hi)
    best = None
    for k in range(3):
        half = max(0.5 * float(hi[k] - lo[k]), 1.0)
        e = np.tile(c, (2, 1))
        e[0, k] -= half
        e[1, k] += half
        w = np.einsum("mab,eb->mea", poses[:, :3, :3], e) + poses[:, None, :3, 3]
        D = float(np.linalg.norm(w - w[0], axis=-1).max())
        if best is None or D < best[0]:
            best = (D, k, half)
    D, k, half = best
    if D > PROOF_EXT_MM:
        return None
    d = v - c
    s = d[:, k].copy()
    d[:, k] = 0.0
    r = float(np.sqrt((d * d).sum(axis=1)).max())
    T0 = poses[0]
    u = T0[:3, k] / np.linalg.norm(T0[:3, k])
    p0 = T0[:3, :3] @ c + T0[:3, 3]
    ax = D + 2.0 * r * D / (2.0 * half)
    return SpinAxis(p0, u, r + D, float(s.min()) - ax, float(s.max()) + ax)


def lens_area_mm2(d: float, r1: float, r2: float) -> float:
    """Area (mm^2) of the intersection of two discs of radii r1, r2 whose centres are d apart."""
    if d >= r1 + r2:
        return 0.0
    if d <= abs(r1 - r2):
        return math.pi * min(r1, r2) ** 2
    a1 = math.acos(max(-1.0, min(1.0, (d * d + r1 * r1 - r2 * r2) / (2.0 * d * r1))))
    a2 = math.acos(max(-1.0, min(1.0, (d * d + r2 * r2 - r1 * r1) / (2.0 * d * r2))))
    k = 0.5 * math.sqrt(max(0.0, (-d + r1 + r2) * (d + r1 - r2) * (d - r1 + r2) * (d + r1 + r2)))
    return max(0.0, r1 * r1 * a1 + r2 * r2 * a2 - k)


def overlap_bound_mm3(a: SpinAxis, b: SpinAxis) -> float:
    """Upper bound (mm^3) of the intersection volume of two spinning parts at any pose (inf: axes not parallel)."""
    if np.linalg.norm(np.cross(a.direction, b.direction)) > 1e-9:
        return math.inf
    u = a.direction
    sign = 1.0 if float(u @ b.direction) > 0 else -1.0
    off = float((b.point - a.point) @ u)
    b_lo, b_hi = sorted((off + sign * b.s_lo, off + sign * b.s_hi))
    h = min(a.s_hi, b_hi) - max(a.s_lo, b_lo)
    if h <= 0.0:
        return 0.0
    dv = b.point - a.point
    d = float(np.linalg.norm(dv - (dv @ u) * u))
    return lens_area_mm2(d, a.radius_mm, b.radius_mm) * h
