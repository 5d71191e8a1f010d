"""Pin clearance measured on the meshes: the radial gap between a dowel pin and the hole of a joint member.

Geometry. In the pin's own frame the pin's axis is its longest bounding-box axis through the box centre,
``z`` below, spanning [z0, z1]; ``r_pin`` is the largest distance of a pin vertex from that axis, so the whole
pin mesh lies inside the cylinder C = {rho <= r_pin, z0 <= z <= z1}. The member mesh is placed in the same
frame and clipped to the slab z0 <= z <= z1 (each triangle exactly, as a convex polygon); ``gap`` is the least
distance rho of that clipped surface from the axis minus ``r_pin`` (0 - r_pin if the axis pierces the member).
It is a rigorous lower bound of the mesh-to-mesh distance across the bore, and equals it for a pin whose
vertices lie on its circle (an inscribed polygon, as both the tessellator and the prism recipes make it).

Chord allowance. A hole of radius R tessellated at angular step ``a`` has flat facets whose midpoints sit the
sagitta s = R (1 - cos(a / 2)) nearer the axis than the true circle, so the mesh gap under-reads the B-rep
clearance by up to s. BRepMesh bounds both the deflection (``lin``) and the angle (``ang``) of
``gripcad.cad.TESSELLATION[fidelity]``, and the prism recipes use finer polygons, so

    chord_allowance = min(lin, R_hi (1 - cos(ang / 2))),   R_hi = r_pin + gap + lin  (an upper bound of R).

The check passes when ``gap >= print_clearance - chord_allowance``; the report carries the mesh gap, the
allowance and the template's declared clearance side by side.

Proof of clearance over the motion (used to skip a pin pair's narrow phase, see :func:`proves_clear`): if the
pin's axis segment moves by at most D in the member's frame over a sweep, then at every pose the pin lies within
rho <= r_pin + D and z0 - D <= z <= z1 + D of the reference axis. The gap is measured on the slab widened by
``PROOF_EXT_MM``, so D <= PROOF_EXT_MM and gap_ext > D prove the pin touches the member at no pose of the sweep.
A pin turning in its hole has D = 0 (to round-off): one measurement replaces every fcl query of the pair.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: axial and radial widening (mm) of the reference slab for the motion proof; the axis of a revolute pin does
#: not move at all in its member's frame, so any small positive value works (it only absorbs round-off).
PROOF_EXT_MM = 0.05


@dataclass(frozen=True)
class PinFrame:
    """The pin's axis in its part frame: ``centre`` (3,) mm, ``axis`` index of the longest box axis,
    ``half_len`` mm, ``r_pin`` mm (max vertex distance from the axis)."""

    centre: np.ndarray
    axis: int
    half_len: float
    r_pin: float

    @property
    def perm(self) -> list[int]:
        """Coordinate order putting the axis last (a cyclic, hence proper, permutation)."""
        return [(self.axis + 1) % 3, (self.axis + 2) % 3, self.axis]

    def ends(self) -> np.ndarray:
        """(2, 3) the axis segment's end points in the pin's part frame (mm)."""
        e = np.tile(self.centre, (2, 1))
        e[0, self.axis] -= self.half_len
        e[1, self.axis] += self.half_len
        return e


def pin_frame(vertices: np.ndarray) -> PinFrame:
    """:class:`PinFrame` of a pin mesh, vertices (n, 3) mm in its part frame."""
    v = np.asarray(vertices, dtype=np.float64)
    lo, hi = v.min(axis=0), v.max(axis=0)
    k = int(np.argmax(hi - lo))
    c = 0.5 * (lo + hi)
    d = v - c
    d[:, k] = 0.0
    return PinFrame(c, k, 0.5 * float(hi[k] - lo[k]), float(np.sqrt((d * d).sum(axis=1)).max()))


def to_pin_frame(pf: PinFrame, T_pin: np.ndarray, T_member: np.ndarray, vertices: np.ndarray) -> np.ndarray:
    """Member vertices (n, 3) placed by T_member (4, 4) expressed in the pin's axis frame (axis = z, origin at
    the axis centre). T_pin (4, 4): the pin's pose in the same world."""
    M = np.linalg.solve(T_pin, T_member)
    w = vertices @ M[:3, :3].T + M[:3, 3] - pf.centre
    return w[:, pf.perm]




def axis_distance(tri: np.ndarray, z0: float, z1: float) -> tuple[float, np.ndarray]:
    """Least distance (mm) from the z axis of the triangles ``tri`` (N, 3, 3) clipped to z0 <= z <= z1, and the
    nearest point (3,) (NaN when no triangle reaches the slab: distance +inf).

    A clipped triangle is a convex polygon whose boundary is made of (i) the part of each edge inside the slab
    (one interval of the edge, z being linear along it) and (ii) the chord where each plane z = z0, z1 cuts the
    triangle (between its crossings of two edges). Projected on xy, its distance to the origin is 0 when the
    axis pierces it inside the slab, else the least distance to those <= 9 boundary segments. Vectorised.
    """
    tri = np.asarray(tri, dtype=np.float64)
    z = tri[..., 2]
    keep = (z.max(axis=1) >= z0) & (z.min(axis=1) <= z1)
    tri = tri[keep]
    if tri.shape[0] == 0:
        return np.inf, np.full(3, np.nan)
    a, b = tri, np.roll(tri, -1, axis=1)  # edges (N, 3, 3): a -> b
    za, dz = a[..., 2], b[..., 2] - a[..., 2]
    flat = np.abs(dz) < 1e-15
    dzs = np.where(flat, 1.0, dz)
    t0, t1 = (z0 - za) / dzs, (z1 - za) / dzs
    lo = np.where(flat, 0.0, np.maximum(np.minimum(t0, t1), 0.0))
    hi = np.where(flat, 1.0, np.minimum(np.maximum(t0, t1), 1.0))
    ok_edge = np.where(flat, (za >= z0) & (za <= z1), lo <= hi)
    S0 = [a + lo[..., None] * (b - a)]  # (N, 3, 3) edge pieces inside the slab
    S1 = [a + hi[..., None] * (b - a)]
    ok = [ok_edge]
    for t in (t0, t1):  # chords of the two planes: segments between crossings on two different edges
        c_ok = ~flat & (t >= 0.0) & (t <= 1.0)
        X = a + np.clip(t, 0.0, 1.0)[..., None] * (b - a)
        for i, j in ((0, 1), (1, 2), (2, 0)):
            S0.append(X[:, i:i + 1])
            S1.append(X[:, j:j + 1])
            ok.append((c_ok[:, i] & c_ok[:, j])[:, None])
    A, B, V = np.concatenate(S0, axis=1), np.concatenate(S1, axis=1), np.concatenate(ok, axis=1)  # (N, 9, ..)
    ab = B[..., :2] - A[..., :2]
    L2 = (ab * ab).sum(-1)
    t = np.clip(-(A[..., :2] * ab).sum(-1) / np.where(L2 > 0, L2, 1.0), 0.0, 1.0)
    Q = A + t[..., None] * (B - A)
    dq = np.where(V, np.hypot(Q[..., 0], Q[..., 1]), np.inf)
    k = dq.argmin(axis=1)
    rows = np.arange(tri.shape[0])
    best, pt = dq[rows, k], Q[rows, k]
    # axis piercing the triangle inside the slab (2-D barycentric of the origin)
    e1, e2 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    det = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    nz = np.abs(det) > 1e-12
    dd = np.where(nz, det, 1.0)
    u = (-tri[:, 0, 0] * e2[:, 1] + tri[:, 0, 1] * e2[:, 0]) / dd
    v = (-tri[:, 0, 1] * e1[:, 0] + tri[:, 0, 0] * e1[:, 1]) / dd
    zh = tri[:, 0, 2] + u * e1[:, 2] + v * e2[:, 2]
    pierce = nz & (u >= 0) & (v >= 0) & (u + v <= 1) & (zh >= z0) & (zh <= z1)
    best = np.where(pierce, 0.0, best)
    pt = np.where(pierce[:, None], np.column_stack([np.zeros((zh.size, 2)), zh]), pt)
    i = int(np.argmin(best))
    return float(best[i]), pt[i]


@dataclass(frozen=True)
class PinFit:
    """Measured fit of one pin in one joint member (mm). ``gap_mm``: radial mesh gap on the pin's slab;
    ``gap_ext_mm``: the same on the slab widened by PROOF_EXT_MM (for :func:`proves_clear`);
    ``chord_mm``: the chord allowance; ``declared_mm``: the template's Joint.clearance_mm."""

    pin: str
    member: str
    gap_mm: float
    gap_ext_mm: float
    r_pin_mm: float
    chord_mm: float
    declared_mm: float
    where_mm: tuple[float, float, float]  # nearest member point, world frame at the reference pose


def chord_allowance_mm(r_hole_mm: float, lin_mm: float, ang_rad: float) -> float:
    """min(lin, R (1 - cos(ang / 2))): the sagitta of a tessellation chord on a circle of radius R."""
    return float(min(lin_mm, r_hole_mm * (1.0 - np.cos(0.5 * ang_rad))))


def measure(pin_name: str, member_name: str, pin_vertices: np.ndarray, member_vertices: np.ndarray,
            member_faces: np.ndarray, T_pin: np.ndarray, T_member: np.ndarray, *, lin_mm: float, ang_rad: float,
            declared_mm: float) -> tuple[PinFit, PinFrame]:
    """Radial gap of one pin (vertices in its part frame, placed by T_pin (4, 4)) in one member mesh (placed by
    T_member (4, 4)) at one pose; see the module docstring."""
    pf = pin_frame(pin_vertices)
    w = to_pin_frame(pf, T_pin, T_member, np.asarray(member_vertices, dtype=np.float64))
    faces = np.asarray(member_faces)
    # cheap prefilter (exact): a vertex inside the pin's slab bounds the answer from above by its distance U,
    # so only triangles whose xy box comes within U of the axis can hold the nearest point of either slab
    h, e = pf.half_len, pf.half_len + PROOF_EXT_MM
    inside = np.abs(w[:, 2]) <= h
    if np.any(inside):
        U = float(np.hypot(w[inside, 0], w[inside, 1]).min())
        tz = w[faces, 2]
        lo, hi = w[faces, :2].min(axis=1), w[faces, :2].max(axis=1)
        m = np.maximum(np.maximum(lo, -hi), 0.0)
        faces = faces[(np.hypot(m[:, 0], m[:, 1]) <= U) & (tz.max(axis=1) >= -e) & (tz.min(axis=1) <= e)]
    tri = w[faces]
    d_ext, pt = axis_distance(tri, -e, e)
    if np.isfinite(d_ext) and abs(pt[2]) <= h:
        d = d_ext  # the widened slab's nearest point lies in the pin's own slab: both minima agree
    else:
        d, pt = axis_distance(tri, -h, h)
    gap, gap_ext = d - pf.r_pin, d_ext - pf.r_pin
    chord = chord_allowance_mm(pf.r_pin + max(gap, 0.0) + lin_mm, lin_mm, ang_rad)
    if np.all(np.isfinite(pt)):
        local = np.empty(3)
        local[pf.perm] = pt
        where = tuple(float(x) for x in (T_pin[:3, :3] @ (local + pf.centre) + T_pin[:3, 3]))
    else:
        where = (float("nan"),) * 3
    return PinFit(pin_name, member_name, float(gap), float(gap_ext), pf.r_pin, chord, float(declared_mm),
                  where), pf


def axis_drift_mm(pf: PinFrame, T_pin: np.ndarray, T_member: np.ndarray, rel_ref: np.ndarray) -> float:
    """Largest displacement (mm) of the pin's axis segment in the member's frame over the poses T_pin,
    T_member (m, 4, 4), against its placement ``rel_ref`` (4, 4, pin -> member) at the measured pose. The
    displacement of a segment point is affine along the segment, so its maximum is at an end point.
    NaN (unreachable) states are ignored: the sweeps skip them."""
    e = pf.ends()
    # rigid inverse of the member pose: p_member = Rm^T (Tp e - tm)
    w = np.einsum("mab,eb->mea", T_pin[:, :3, :3], e) + T_pin[:, None, :3, 3] - T_member[:, None, :3, 3]
    pts = np.einsum("mba,meb->mea", T_member[:, :3, :3], w)  # (m, 2, 3)
    ref = e @ rel_ref[:3, :3].T + rel_ref[:3, 3]
    d = np.linalg.norm(pts - ref, axis=-1)
    d = d[np.all(np.isfinite(d), axis=1)]  # unreachable (NaN) states are never tested: nothing to prove there
    return float(d.max()) if d.size else 0.0


def proves_clear(fit: PinFit, drift_mm: float) -> bool:
    """True when the pin cannot touch its member at any pose whose axis drift is ``drift_mm`` (see module)."""
    return drift_mm <= PROOF_EXT_MM and fit.gap_ext_mm > drift_mm
