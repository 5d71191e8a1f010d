"""Adaptive closing of a gripper on the true object, for all samples at once (numba).

Semantics (decided by the lead):

* A sample pose puts the open gripper's palm centre on a surface point, approaching along the inward normal
  (``sampling``). The palm centre is the point of the approach axis at the top of the static parts
  (``ClosingModel.palm_z``: 0 for a flat palm face, the top of the pivot cheeks for robotiq_like), so that the
  palm touches rather than pierces the object. "Penetrates" = some probe point of the open gripper (every
  instance, fingers at q = 0) deeper than ``GraspConfig.open_penetration_mm``. ``GraspConfig.approach``:
  "touch" (the lead's rule): a penetrating sample is discarded and the next one of the seeded stream drawn,
  until ``n_grasps`` valid samples or ``max_attempts_factor * n_grasps`` draws; "retract" (the default): the
  open gripper first backs off along -z_g to the first standoff where it no longer penetrates (a sample whose
  palm can touch is unchanged) and is discarded only if that needs more than ``max_standoff_mm``. Why the
  default deviates: the robotiq_like base is 100 mm wide with pivot cheeks and gears above the palm, so on
  69 mm EGAD objects ~99.5 % of touching samples penetrate (E1: 18 valid of 4000 draws), which leaves Q to a
  handful of grasps; with "retract" 500 valid grasps take ~3800 draws.
* Each finger closes **independently** (the object is assumed to comply / centre itself, as in the paper):
  phase 1 is the parallel mode ``q_spring = q_driver = t``, t rising from 0. At the first contact:
  a proximal link (role "proximal", the spring link) -> encompassing: ``q_spring`` freezes and ``q_driver``
  keeps rising until a distal link (follower/pad) touches, the curl limit ``q_driver - q_spring <=
  curl_limit_rad`` or ``q_max`` is reached; a distal link -> pinch, the finger stops; a drive link
  (driver/coupler) -> the finger is blocked and stops. Same-step ties: drive beats distal beats proximal.
  A template without a proximal link (``baxter_parallel``) therefore always pinches.
* Contact: a probe point of a part (its mesh vertices, area-weighted surface samples at ``point_spacing_mm`` and
  points every ``edge_spacing_mm`` along its convex crease edges, in the part frame) whose object SDF is
  <= ``contact_tol_mm`` (0: the first state in contact, as the reference's first colliding fcl step). Measured
  against the fcl reference (scripts/bench_grasps.py), the angle disagreement had three causes: stopping
  0.25 mm before contact (a slow spring-link point needs > 1 deg to cover it), the 2 mm face samples missing
  a link's edge that crosses an object ridge (fcl sees the triangles intersect while every face sample is
  still outside; the edge samples fix it), and the trilinear SDF overestimating clearance by ~0.1 mm at sharp
  object features (left: < 1/4 of a 0.25-deg step at the fingertip). Points are grouped in
  clusters (<= 5 mm voxels) and super-clusters (15 mm) with bounding spheres, and each instance has one
  bounding sphere, so a step far from the object costs one SDF lookup per instance. The kernels use fast-math
  without the no-NaN/no-inf flags (deterministic: seeded runs stay identical).
* Angles live on a grid of ``q_step_rad`` (0.25 deg default). Steps are sized by distance: with ``d`` a lower
  bound of the clearance of the finger and ``L`` the largest speed (mm/rad) of any vertex of its moving parts,
  the next step is ``floor((d - tol) / (L dq))`` grid steps (>= ``min_step_grid``, 2 deg); after a step that
  lands in contact, a bisection over the grid finds the first contact index. The answer is exact to one grid
  step (0.25 deg), up to the probe spacing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np

ROLE_CODES = {"ground": 0, "drive": 1, "proximal": 2, "distal": 3}
# finger outcome codes
F_MISSED, F_PINCH, F_ENCOMPASS, F_BLOCKED = 0, 1, 2, 3
FINGER_MODES = ("missed", "pinch", "encompassing", "blocked")
_CLUSTER_MM = 5.0
_SUPER = 3  # a super-cluster is 3 x 3 x 3 cluster voxels (15 mm)


@dataclass(frozen=True, eq=False)
class Probe:
    """Probe points of one part (part frame), sorted by cluster.

    points : (p, 3) mm; cl_start/cl_end : (c,) index ranges into points; cl_centre (c, 3) mm; cl_radius (c,) mm;
    centre (3,), radius: bounding sphere of the part (mm); vertices : (v, 3) mm (for speed bounds); sc_*: the
    clusters grouped in super-clusters with bounding spheres (a second level of the early-out).
    """

    points: np.ndarray
    cl_start: np.ndarray
    cl_end: np.ndarray
    cl_centre: np.ndarray
    cl_radius: np.ndarray
    centre: np.ndarray
    radius: float
    vertices: np.ndarray
    sc_start: np.ndarray  # (s,) super-cluster ranges into the clusters (15 mm voxels)
    sc_end: np.ndarray
    sc_centre: np.ndarray  # (s, 3)
    sc_radius: np.ndarray  # (s,)


def _edge_samples(v: np.ndarray, f: np.ndarray, spacing_mm: float, crease_deg: float = 20.0) -> np.ndarray:
    """Points (e, 3) mm every ``spacing_mm`` along the part's convex crease edges (dihedral > ``crease_deg``).

    A convex edge of a link crossing a ridge of the object is the contact the face samples see last: the two
    meshes intersect (the reference's fcl collide says so) while every face sample is still outside."""
    if spacing_mm <= 0 or len(f) < 2:
        return np.zeros((0, 3))
    e = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
    fid = np.tile(np.arange(len(f)), 3)
    order = np.lexsort((e[:, 1], e[:, 0]))
    e, fid = e[order], fid[order]
    same = np.all(e[1:] == e[:-1], axis=1)
    k = np.flatnonzero(same)  # edge shared by faces fid[k], fid[k+1] (manifold meshes: exactly two)
    tri = v[f]
    fn = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    fn /= np.maximum(np.linalg.norm(fn, axis=1, keepdims=True), 1e-300)
    n1, n2 = fn[fid[k]], fn[fid[k + 1]]
    crease = np.einsum("ij,ij->i", n1, n2) < np.cos(np.radians(crease_deg))
    # convex: the second face's far vertex lies behind the first face's plane
    far = tri[fid[k + 1]].sum(axis=1) - v[e[k, 0]] - v[e[k, 1]]
    convex = np.einsum("ij,ij->i", far - v[e[k, 0]], n1) < 0
    ed = e[k[crease & convex]]
    if not len(ed):
        return np.zeros((0, 3))
    a, b = v[ed[:, 0]], v[ed[:, 1]]
    m = np.maximum(np.ceil(np.linalg.norm(b - a, axis=1) / spacing_mm).astype(np.int64) - 1, 0)
    idx = np.repeat(np.arange(len(ed)), m)
    t = (np.arange(m.sum()) - np.repeat(np.cumsum(m) - m, m) + 1) / np.repeat(m + 1, m)
    return a[idx] + t[:, None] * (b[idx] - a[idx])


def _row_ids(rows: np.ndarray) -> np.ndarray:
    """``np.unique(rows, axis=0, return_inverse=True)[1]`` for rows (p, d) of non-negative ints, as one int64 key
    per row (mixed radix: the numeric order of the keys is the lexicographic order of the rows), ~10x faster."""
    base = rows.max(axis=0) + 1
    if np.prod(base.astype(np.float64)) >= 2.0**62:
        return np.unique(rows, axis=0, return_inverse=True)[1].ravel()
    key = np.zeros(len(rows), dtype=np.int64)
    for c in range(rows.shape[1]):
        key = key * base[c] + rows[:, c]
    return np.unique(key, return_inverse=True)[1].ravel()


@nb.njit(cache=True)
def _spheres(pts, lo, hi):
    """Centroid (c, 3) and radius (c,) of the point ranges pts[lo[i]:hi[i]] (the same arithmetic as numpy's
    ``mean(axis=0)`` and ``norm(axis=1).max()``: row-sequential sums, then one division)."""
    n = lo.shape[0]
    cen = np.zeros((n, 3))
    rad = np.zeros(n)
    for i in range(n):
        for k in range(3):
            acc = pts[lo[i], k]
            for q in range(lo[i] + 1, hi[i]):
                acc += pts[q, k]
            cen[i, k] = acc / (hi[i] - lo[i])
        best = -np.inf
        for q in range(lo[i], hi[i]):
            dx = pts[q, 0] - cen[i, 0]
            dy = pts[q, 1] - cen[i, 1]
            dz = pts[q, 2] - cen[i, 2]
            d = np.sqrt(dx * dx + dy * dy + dz * dz)
            if d > best:
                best = d
        rad[i] = best
    return cen, rad


def make_probe(vertices: np.ndarray, faces: np.ndarray, spacing_mm: float, *, seed: int = 0,
               edge_spacing_mm: float = 0.0) -> Probe:
    """Probe points of a part mesh: vertices (v, 3) mm + area-weighted samples, ~1 per spacing_mm^2, + points
    every ``edge_spacing_mm`` along its convex crease edges (0 = none)."""
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    tri = v[f]
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    n = int(np.ceil(area.sum() / spacing_mm**2))
    rng = np.random.default_rng(seed)
    face = np.minimum(np.searchsorted(np.cumsum(area) / area.sum(), rng.random(n)), len(f) - 1)
    r = rng.random((n, 2))
    flip = r.sum(axis=1) > 1
    r[flip] = 1 - r[flip]
    a = tri[face, 0]
    pts = np.vstack([v, a + r[:, :1] * (tri[face, 1] - a) + r[:, 1:] * (tri[face, 2] - a),
                     _edge_samples(v, f, edge_spacing_mm)])
    cell = np.floor((pts - pts.min(axis=0)) / _CLUSTER_MM).astype(np.int64)
    sup = cell // _SUPER
    inv = _row_ids(np.hstack([sup, cell]))  # clusters of a super are adjacent
    order = np.argsort(inv, kind="stable")
    pts = pts[order]
    inv = inv[order]
    nc = int(inv.max()) + 1
    start = np.searchsorted(inv, np.arange(nc))
    end = np.append(start[1:], len(inv))
    centre, rad = _spheres(pts, start.astype(np.int64), end.astype(np.int64))
    lo, hi = v.min(axis=0), v.max(axis=0)
    bc = 0.5 * (lo + hi)
    csup = sup[order][start]  # (c, 3) super cell of each cluster
    brk = np.flatnonzero(np.any(csup[1:] != csup[:-1], axis=1)) + 1
    s_start = np.concatenate([[0], brk]).astype(np.int64)
    s_end = np.append(s_start[1:], nc).astype(np.int64)
    s_centre, s_rad = _spheres(pts, start[s_start].astype(np.int64), end[s_end - 1].astype(np.int64))
    return Probe(np.ascontiguousarray(pts), start.astype(np.int64), end.astype(np.int64), centre, rad, bc,
                 float(np.linalg.norm(pts - bc, axis=1).max()), v, s_start, s_end, s_centre, s_rad)


@dataclass(frozen=True, eq=False)
class ClosingModel:
    """Everything the closing kernel needs for one design, flattened for numba.

    Instances are numbered 0..I-1 (``names``). Finger instances carry pose tables on the angle grid:
    ``p1`` (I, J+1, 3, 4) parallel mode at q = j dq; ``p2`` (I_f, J+1, K+1, 3, 4) encompassing mode with the
    spring frozen at j dq and the driver at (j + k) dq, one row per *finger* instance only: instance i's row is
    ``p2_row[i]`` (-1 for a static instance, which has no row). Static instances have ``p0`` (I, 3, 4).
    NaN = no loop closure.
    """

    names: tuple[str, ...]
    links: tuple[str, ...]
    role: np.ndarray          # (I,) ROLE_CODES
    finger: np.ndarray        # (I,) finger index, -1 static
    fingers: tuple[str, ...]
    is_palm: np.ndarray       # (I,) bool: static (base, palm, adapter, ...) instances
    pts: np.ndarray           # (P, 3) all probe points, instance-major
    cl_start: np.ndarray      # (C,)
    cl_end: np.ndarray
    cl_centre: np.ndarray     # (C, 3)
    cl_radius: np.ndarray
    inst_cl: np.ndarray       # (I, 2) cluster range per instance
    sc_start: np.ndarray      # (S,) cluster range per super-cluster
    sc_end: np.ndarray
    sc_centre: np.ndarray     # (S, 3)
    sc_radius: np.ndarray     # (S,)
    inst_sc: np.ndarray       # (I, 2) super-cluster range per instance
    inst_centre: np.ndarray   # (I, 3)
    inst_radius: np.ndarray   # (I,)
    p0: np.ndarray
    p1: np.ndarray
    p2: np.ndarray
    speed1: np.ndarray        # (I,) mm/rad bound in phase 1
    speed2: np.ndarray        # (I,) mm/rad bound in phase 2
    dq: float
    j_max: np.ndarray         # (F,) last valid phase-1 index per finger
    k_max: np.ndarray         # (F, J+1) last valid phase-2 k per finger and spring index
    has_proximal: np.ndarray  # (F,) bool
    palm_z: float             # mm: highest point of the static parts along +z (the palm surface)
    p2_row: np.ndarray        # (I,) int64 row of p2 per instance, -1 static
    all_rows: np.ndarray      # (I,) int64 0..I-1 (the rows of p1)


_PROBES: dict[tuple, Probe] = {}


def _probe_for(part_mesh, spacing_mm: float, edge_spacing_mm: float = 0.0) -> Probe:
    import hashlib

    v = np.ascontiguousarray(part_mesh.vertices, dtype=np.float64)
    f = np.ascontiguousarray(part_mesh.faces, dtype=np.int64)
    k = (hashlib.blake2b(v.tobytes() + f.tobytes(), digest_size=16).hexdigest(), float(spacing_mm),
         float(edge_spacing_mm))
    pr = _PROBES.get(k)
    if pr is None:
        pr = make_probe(v, part_mesh.faces, spacing_mm, edge_spacing_mm=edge_spacing_mm)
        if len(_PROBES) > 256:
            _PROBES.clear()
        _PROBES[k] = pr
    return pr


def _box_corners(v: np.ndarray) -> np.ndarray:
    """The 8 corners (8, 3) of the part's bounding box. A point's displacement under a rigid motion is convex
    in the point, so no point of the part moves further than the farthest corner of a box containing it."""
    lo, hi = v.min(axis=0), v.max(axis=0)
    return np.array([[(lo, hi)[i][0], (lo, hi)[j][1], (lo, hi)[k][2]] for i in (0, 1) for j in (0, 1) for k in (0, 1)])


def _speed(tables: np.ndarray, verts: np.ndarray, dq: float) -> float:
    """Max |dx/dq| (mm/rad) of verts (v, 3) over consecutive poses (rows, n, 3, 4) along the state axis."""
    t = np.ascontiguousarray(tables.reshape(-1, tables.shape[-3], 3, 4))
    return _speed_nb(t, np.ascontiguousarray(verts, dtype=np.float64)) / dq


@nb.njit(cache=True)
def _mark_nonfinite(table, bad):
    """bad (a, b) |= some entry of the pose table[a, b] (a, b, 3, 4) is not finite (one pass, no temporaries)."""
    for a in range(table.shape[0]):
        for b in range(table.shape[1]):
            if bad[a, b]:
                continue
            for r in range(3):
                for c in range(4):
                    if not np.isfinite(table[a, b, r, c]):
                        bad[a, b] = True
    return bad


@nb.njit(cache=True)
def _speed_nb(tables, verts):
    """max over rows r, states j, verts v of |x(r, j+1, v) - x(r, j, v)|: every state's verts are transformed
    once (strict IEEE, the same expression per coordinate as a per-pair transform, so the same bits)."""
    best = 0.0
    n_s = tables.shape[1]
    nv = verts.shape[0]
    x = np.empty((n_s, nv, 3))
    fin = np.empty(n_s, dtype=np.bool_)
    for r in range(tables.shape[0]):
        for j in range(n_s):
            a = tables[r, j]
            fin[j] = np.isfinite(a[0, 0])
            if not fin[j]:
                continue
            for v in range(nv):
                for i in range(3):
                    x[j, v, i] = a[i, 0] * verts[v, 0] + a[i, 1] * verts[v, 1] + a[i, 2] * verts[v, 2] + a[i, 3]
        for j in range(n_s - 1):
            if not (fin[j] and fin[j + 1]):
                continue
            for v in range(nv):
                d2 = 0.0
                for i in range(3):
                    d2 += (x[j + 1, v, i] - x[j, v, i]) ** 2
                if d2 > best:
                    best = d2
    return np.sqrt(best)


def build_model(kin, part_meshes: dict, config) -> ClosingModel:
    """The closing model of one design. kin: Kinematics protocol; part_meshes: {part: PartMesh} (mm)."""
    dq = float(config.q_step_rad)
    q_max = float(kin.q_limits_rad[1])
    J = max(1, int(np.floor(q_max / dq + 1e-9)))
    K = int(np.floor(min(float(kin.curl_limit_rad), q_max) / dq + 1e-9))
    fingers = tuple(kin.fingers)
    static = kin.static_poses()
    insts = [i for i in kin.instances if i.part in part_meshes]
    names = tuple(i.name for i in insts)
    n_i = len(insts)
    role = np.array([ROLE_CODES.get(kin.link_roles.get(i.link, "ground"), 0) for i in insts], dtype=np.int64)
    finger = np.array([fingers.index(i.finger) if i.finger is not None else -1 for i in insts], dtype=np.int64)
    role[finger < 0] = 0
    p0 = np.full((n_i, 3, 4), np.nan)
    p1 = np.full((n_i, J + 1, 3, 4), np.nan)
    # p2 holds the finger instances only (static ones have no phase-2 motion; ~2/3 of a 28-instance table);
    # every row is written below (valid states) or set NaN (over states)
    p2_row = np.full(n_i, -1, dtype=np.int64)
    p2_row[finger >= 0] = np.arange(int((finger >= 0).sum()))
    p2 = np.empty((int((finger >= 0).sum()), J + 1, K + 1, 3, 4))
    q1 = np.arange(J + 1) * dq
    qs2 = np.repeat(q1, K + 1)
    qd2 = qs2 + np.tile(np.arange(K + 1) * dq, J + 1)
    over = qd2 > q_max + 1e-9
    keep = ~over  # the states past q_max are NaN: not computed (the template's poses are per state)
    has_prox = np.zeros(len(fingers), dtype=bool)
    for fi, fname in enumerate(fingers):
        t1 = kin.finger_poses(fname, q1, q1)
        t2 = kin.finger_poses(fname, qd2[keep], qs2[keep]) if K > 0 else {}
        for ii, inst in enumerate(insts):
            if inst.finger != fname:
                continue
            p1[ii] = np.asarray(t1[inst.name])[:, :3, :]
            if K > 0:
                flat = p2[p2_row[ii]].reshape((J + 1) * (K + 1), 3, 4)  # a view
                flat[keep] = np.asarray(t2[inst.name])[:, :3, :]
                flat[over] = np.nan
            else:
                p2[p2_row[ii], :, 0] = p1[ii]
            has_prox[fi] |= role[ii] == ROLE_CODES["proximal"]
    for ii, inst in enumerate(insts):
        if inst.finger is None:
            p0[ii] = np.asarray(static[inst.name])[:3, :]
        else:
            p0[ii] = p1[ii, 0]
    probes = [_probe_for(part_meshes[i.part], config.point_spacing_mm, config.edge_spacing_mm) for i in insts]
    pts, cs, ce, cc, cr, icl = [], [], [], [], [], []
    ss, se, sc, sr, isc = [], [], [], [], []
    np_off = nc_off = ns_off = 0
    for pr in probes:
        pts.append(pr.points)
        cs.append(pr.cl_start + np_off)
        ce.append(pr.cl_end + np_off)
        cc.append(pr.cl_centre)
        cr.append(pr.cl_radius)
        icl.append((nc_off, nc_off + len(pr.cl_start)))
        ss.append(pr.sc_start + nc_off)
        se.append(pr.sc_end + nc_off)
        sc.append(pr.sc_centre)
        sr.append(pr.sc_radius)
        isc.append((ns_off, ns_off + len(pr.sc_start)))
        np_off += len(pr.points)
        nc_off += len(pr.cl_start)
        ns_off += len(pr.sc_start)
    speed1 = np.zeros(n_i)
    speed2 = np.zeros(n_i)
    for ii, pr in enumerate(probes):
        if finger[ii] >= 0:
            hv = _box_corners(pr.vertices)
            speed1[ii] = _speed(p1[ii][None], hv, dq)
            speed2[ii] = _speed(p2[p2_row[ii]], hv, dq) if K > 0 else 0.0
    # 5 % margin over the finite-difference speed (the grid is fine, the chords are nearly arcs)
    speed1 = 1.05 * speed1 + 1e-6
    speed2 = 1.05 * speed2 + 1e-6
    j_max = np.zeros(len(fingers), dtype=np.int64)
    k_max = np.zeros((len(fingers), J + 1), dtype=np.int64)
    for fi in range(len(fingers)):
        sel = finger == fi
        ok1 = np.all(np.isfinite(p1[sel]), axis=(0, 2, 3))
        bad = np.flatnonzero(~ok1)
        j_max[fi] = (bad[0] - 1) if bad.size else J
        bad2 = np.zeros((J + 1, K + 1), dtype=np.bool_)
        for ii in np.flatnonzero(sel):
            _mark_nonfinite(p2[p2_row[ii]], bad2)  # (J+1, K+1): some entry of some instance's pose is not finite
        k_max[fi] = np.where(bad2.any(axis=1), bad2.argmax(axis=1) - 1, K)
    is_palm = finger < 0
    palm_z = max((float((np.asarray(part_meshes[i.part].vertices) @ p0[ii, 2, :3]).max() + p0[ii, 2, 3])
                  for ii, i in enumerate(insts) if i.finger is None), default=0.0)
    return ClosingModel(names, tuple(i.link for i in insts), role, finger, fingers, is_palm,
                        np.vstack(pts), np.concatenate(cs), np.concatenate(ce), np.vstack(cc), np.concatenate(cr),
                        np.array(icl, dtype=np.int64), np.concatenate(ss), np.concatenate(se), np.vstack(sc),
                        np.concatenate(sr), np.array(isc, dtype=np.int64), np.array([pr.centre for pr in probes]),
                        np.array([pr.radius for pr in probes]), p0, p1, p2, speed1, speed2, dq, j_max, k_max,
                        has_prox, palm_z, p2_row, np.arange(n_i, dtype=np.int64))


def palm_offset(model: ClosingModel) -> np.ndarray:
    """(4, 4) translation by -palm_z along +z: composed after a sample pose (``sample @ palm_offset``) it puts
    the palm surface, not the gripper origin, on the sampled point (templates with pivot cheeks above z = 0)."""
    t = np.eye(4)
    t[2, 3] = -model.palm_z
    return t


@dataclass(frozen=True, eq=False)
class ClosingResult:
    """Per sample s and finger f: ``finger_mode`` (n, F) codes (FINGER_MODES), ``j_spring``/``j_driver`` (n, F)
    grid indices (angles = index * dq rad), ``touch`` (n, I) bool: instance in contact at the final state."""

    finger_mode: np.ndarray
    j_spring: np.ndarray
    j_driver: np.ndarray
    dq: float
    n_states: int = 0  # finger states probed (a cost measure)

    @property
    def q_spring_rad(self) -> np.ndarray:
        return self.j_spring * self.dq

    @property
    def q_driver_rad(self) -> np.ndarray:
        return self.j_driver * self.dq


def _kernel_args(model, sdf):
    return (sdf.values, sdf.origin, float(sdf.spacing), model.pts, model.cl_start, model.cl_end, model.cl_centre,
            model.cl_radius, model.inst_cl, model.inst_centre, model.inst_radius, model.sc_start, model.sc_end,
            model.sc_centre, model.sc_radius, model.inst_sc)


def open_clearance(model: ClosingModel, sdf, poses: np.ndarray, stop_below_mm: float) -> np.ndarray:
    """Lower bound of the open gripper's clearance (mm) per sample (n,); exact once below ``stop_below_mm``.

    poses : (n, 4, 4) gripper -> object. Negative = penetration.
    """
    out = np.empty(len(poses))
    _open_clearance(*_kernel_args(model, sdf), model.p0, np.ascontiguousarray(poses[:, :3, :]), stop_below_mm, out)
    return out


def standoff(model: ClosingModel, sdf, poses: np.ndarray, allowed_mm: float, max_mm: float) -> np.ndarray:
    """Retreat (mm) along -z of each pose (n, 4, 4) at which the open gripper is no deeper than ``allowed_mm``:
    0 where the palm can touch the point, inf when still penetrating at ``max_mm``, else the boundary found by
    bisection on [0, max_mm] to 0.25 mm (the first clear standoff when clearance grows with the retreat)."""
    out = np.empty(len(poses))
    _standoff(*_kernel_args(model, sdf), model.p0, np.ascontiguousarray(poses[:, :3, :]), -float(allowed_mm),
              float(max_mm), out)
    return out


def close(model: ClosingModel, sdf, poses: np.ndarray, tol_mm: float, min_step_grid: int = 8) -> ClosingResult:
    """Close every finger of every sample. poses : (n, 4, 4) gripper -> object frame (mm).

    ``min_step_grid``: smallest march step in grid steps (8 x 0.25 deg = 2 deg; GraspConfig); a step that
    lands in contact (or penetration) is refined by bisection to the grid, so the answer keeps the grid's
    resolution. A feature thinner than one step's motion (< ~2.3 mm at the fingertip) could be stepped over."""
    n = len(poses)
    nf = len(model.fingers)
    mode = np.zeros((n, nf), dtype=np.int64)
    js = np.zeros((n, nf), dtype=np.int64)
    jd = np.zeros((n, nf), dtype=np.int64)
    counter = np.zeros(1, dtype=np.int64)
    _close_all(*_kernel_args(model, sdf), model.role, model.finger, model.p1, model.p2, model.all_rows,
               model.p2_row, model.speed1, model.speed2, model.dq, model.j_max, model.k_max,
               np.ascontiguousarray(poses[:, :3, :]), float(tol_mm), mode, js, jd, counter, max(1, int(min_step_grid)))
    return ClosingResult(mode, js, jd, model.dq, int(counter[0]))


# ---------------------------------------------------------------------------------------------- numba kernels
from gripcad.grasp.sdf import sdf_at  # noqa: E402  (numba needs the jitted function object)

_FM = {"contract", "arcp", "nsz", "reassoc"}  # fast-math without no-NaN/no-inf assumptions (inf sentinels)


@nb.njit(cache=True, inline="always")
def _compose(t, p, m):
    """m = t o p for (3, 4) rigid transforms."""
    for i in range(3):
        for j in range(4):
            s = t[i, 0] * p[0, j] + t[i, 1] * p[1, j] + t[i, 2] * p[2, j]
            if j == 3:
                s += t[i, 3]
            m[i, j] = s


@nb.njit(cache=True, inline="always")
def _sdf_tf(vals, org, h, m, p):
    x = m[0, 0] * p[0] + m[0, 1] * p[1] + m[0, 2] * p[2] + m[0, 3]
    y = m[1, 0] * p[0] + m[1, 1] * p[1] + m[1, 2] * p[2] + m[1, 3]
    z = m[2, 0] * p[0] + m[2, 1] * p[1] + m[2, 2] * p[2] + m[2, 3]
    return sdf_at(vals, org, h, x, y, z)


@nb.njit(cache=True, fastmath=_FM)
def _inst_clearance(vals, org, h, pts, cs, ce, cc, cr, icl, ic, ir, ss, se, sc, sr, isc, i, m, tol):
    """Lower bound of the clearance of instance i at pose m; when it is <= tol, the SDF of a probe point that is
    within tol (the first one found), so "<= tol" means "in contact" exactly."""
    d0 = _sdf_tf(vals, org, h, m, ic[i]) - ir[i]
    if d0 > tol:
        return d0
    best = 1e30
    for u in range(isc[i, 0], isc[i, 1]):
        du = _sdf_tf(vals, org, h, m, sc[u]) - sr[u]
        if du > tol:
            if du < best:
                best = du
            continue
        for c in range(ss[u], se[u]):
            dc = _sdf_tf(vals, org, h, m, cc[c]) - cr[c]
            if dc > tol:
                if dc < best:
                    best = dc
                continue
            for q in range(cs[c], ce[c]):
                d = _sdf_tf(vals, org, h, m, pts[q])
                if d <= tol:
                    return d  # in contact: callers only need to know that (and any value <= tol)
                if d < best:
                    best = d
    return best


@nb.njit(cache=True, fastmath=_FM)
def _open_clearance(vals, org, h, pts, cs, ce, cc, cr, icl, ic, ir, ss, se, sc, sr, isc, p0, poses, stop, out):
    m = np.empty((3, 4))
    for s in range(poses.shape[0]):
        best = 1e30
        for i in range(p0.shape[0]):
            _compose(poses[s], p0[i], m)
            d = _inst_clearance(vals, org, h, pts, cs, ce, cc, cr, icl, ic, ir, ss, se, sc, sr, isc, i, m, stop)
            if d < best:
                best = d
        out[s] = best


@nb.njit(cache=True, fastmath=_FM)
def _open_min(vals, org, h, pts, cs, ce, cc, cr, icl, ic, ir, ss, se, sc, sr, isc, p0, pose, delta, stop, m, t, first):
    """Open-gripper clearance (lower bound, exact below stop) with the pose retreated by delta along -z."""
    for r in range(3):
        for c in range(3):
            t[r, c] = pose[r, c]
        t[r, 3] = pose[r, 3] - delta * pose[r, 2]
    best = 1e30
    n = p0.shape[0]
    for ii in range(n):
        i = (ii + first[0]) % n  # start with the instance that penetrated last time (move to front)
        _compose(t, p0[i], m)
        d = _inst_clearance(vals, org, h, pts, cs, ce, cc, cr, icl, ic, ir, ss, se, sc, sr, isc, i, m, stop)
        if d < best:
            best = d
            if best < stop:
                first[0] = i
                return best
    return best


@nb.njit(cache=True, fastmath=_FM)
def _standoff(vals, org, h, pts, cs, ce, cc, cr, icl, ic, ir, ss, se, sc, sr, isc, p0, poses, stop, max_mm, out):
    m = np.empty((3, 4))
    t = np.empty((3, 4))
    # one move-to-front state per kind of test (at the point, fully retreated, bisection): a different instance
    # tends to penetrate first in each; the order only changes the work, never a verdict (any instance < stop)
    first = np.zeros(1, dtype=np.int64)
    first0 = np.zeros(1, dtype=np.int64)
    first_max = np.zeros(1, dtype=np.int64)
    for s in range(poses.shape[0]):
        pose = poses[s]
        if _open_min(vals, org, h, pts, cs, ce, cc, cr, icl, ic, ir, ss, se, sc, sr, isc,
                     p0, pose, 0.0, stop, m, t, first0) >= stop:
            out[s] = 0.0
            continue
        if _open_min(vals, org, h, pts, cs, ce, cc, cr, icl, ic, ir, ss, se, sc, sr, isc,
                     p0, pose, max_mm, stop, m, t, first_max) < stop:
            out[s] = np.inf
            continue
        lo = 0.0
        hi = max_mm
        while hi - lo > 0.25:  # bisection to 0.25 mm
            mid = 0.5 * (lo + hi)
            if _open_min(vals, org, h, pts, cs, ce, cc, cr, icl, ic, ir, ss, se, sc, sr, isc,
                         p0, pose, mid, stop, m, t, first) >= stop:
                hi = mid
            else:
                lo = mid
        out[s] = hi


@nb.njit(cache=True, fastmath=_FM)
def _probe_state(vals, org, h, pts, cs, ce, cc, cr, icl, ic, ir, ss, se, sc, sr, isc,
                 role, finger, f, tab, rows, speed, pose, tol,
                 skip_proximal, m, flags, j, dq, last_d, last_j):
    """Clearance-based step (rad, 0 = contact) at grid state j; flags[role] set for touching roles.

    An instance whose clearance at an earlier state ``last_j`` minus its largest motion since (speed * |dj| dq)
    is still above tol is not looked at: that difference is a true lower bound of its clearance now."""
    flags[:] = False
    step = 1e30
    for i in range(role.shape[0]):
        if finger[i] != f or role[i] == 0 or (skip_proximal and role[i] == 2):
            continue
        if last_j[i] >= 0:
            lb = last_d[i] - speed[i] * abs(j - last_j[i]) * dq
            if lb > tol:
                if step > 0.0:
                    st = (lb - tol) / speed[i]
                    if st < step:
                        step = st
                continue
        _compose(pose, tab[rows[i]], m)
        d = _inst_clearance(vals, org, h, pts, cs, ce, cc, cr, icl, ic, ir, ss, se, sc, sr, isc, i, m, tol)
        last_d[i] = d
        last_j[i] = j
        if d <= tol:
            flags[role[i]] = True
            step = 0.0
        elif step > 0.0:
            st = (d - tol) / speed[i]
            if st < step:
                step = st
    return step


@nb.njit(cache=True, fastmath=_FM)
def _march(vals, org, h, pts, cs, ce, cc, cr, icl, ic, ir, ss, se, sc, sr, isc,
           role, finger, f, table, rows, speed, dq, jmax, pose, tol,
           skip_proximal, m, flags, counter, min_adv, last_d, last_j, hit_flags):
    """First contact index along a pose table (rows, jmax+1.., 3, 4); returns (index, hit). Instance i's poses
    are table[rows[i]] (only finger f's instances are looked up).

    last_d/last_j: per-instance clearance cache (see _probe_state), indices on this table; -1 = unknown."""
    j = 0
    prev = -1
    while True:
        counter[0] += 1
        st = _probe_state(vals, org, h, pts, cs, ce, cc, cr, icl, ic, ir, ss, se, sc, sr, isc,
                          role, finger, f, table[:, j], rows, speed,
                          pose, tol, skip_proximal, m, flags, j, dq, last_d, last_j)
        if st == 0.0:
            hit_flags[:] = flags
            break
        if j >= jmax:
            return jmax, False
        prev = j
        adv = int(st / dq)
        if adv < min_adv:
            adv = min_adv
        j = min(j + adv, jmax)
    # bisection between prev (free) and j (contact)
    if prev >= 0:
        lo = prev
        hi = j
        while hi - lo > 1:
            mid = (lo + hi) // 2
            counter[0] += 1
            st = _probe_state(vals, org, h, pts, cs, ce, cc, cr, icl, ic, ir, ss, se, sc, sr, isc,
                              role, finger, f, table[:, mid], rows,
                              speed, pose, tol, skip_proximal, m, flags, mid, dq, last_d, last_j)
            if st == 0.0:
                hi = mid
                hit_flags[:] = flags
            else:
                lo = mid
        j = hi
    flags[:] = hit_flags  # the touching roles at the first contact state
    return j, True


@nb.njit(cache=True, fastmath=_FM)
def _close_all(vals, org, h, pts, cs, ce, cc, cr, icl, ic, ir, ss, se, sc, sr, isc,
               role, finger, p1, p2, all_rows, p2_row, speed1, speed2, dq, j_max,
               k_max, poses, tol, mode, js, jd, counter, min_adv):
    m = np.empty((3, 4))
    flags = np.zeros(4, dtype=np.bool_)
    hit_flags = np.zeros(4, dtype=np.bool_)
    last_d = np.empty(role.shape[0])
    last_j = np.empty(role.shape[0], dtype=np.int64)
    nf = j_max.shape[0]
    for s in range(poses.shape[0]):
        pose = poses[s]
        for f in range(nf):
            last_j[:] = -1
            j, hit = _march(vals, org, h, pts, cs, ce, cc, cr, icl, ic, ir, ss, se, sc, sr, isc,
                            role, finger, f, p1, all_rows, speed1, dq,
                            j_max[f], pose, tol, False, m, flags, counter, min_adv, last_d, last_j, hit_flags)
            js[s, f] = j
            jd[s, f] = j
            if not hit:
                mode[s, f] = 0
                continue
            if flags[1]:
                mode[s, f] = 3
                continue
            if flags[3]:
                mode[s, f] = 1
                continue
            # proximal blocked first: encompassing, spring frozen at j, driver goes on
            mode[s, f] = 2
            kmax = k_max[f, j]
            if kmax <= 0:
                continue
            # phase 2 starts at the phase-1 contact pose (p2[p2_row[i], j, 0] == p1[i, j]): carry the bounds over
            for i in range(role.shape[0]):
                if last_j[i] >= 0:
                    last_d[i] -= speed1[i] * abs(j - last_j[i]) * dq
                    last_j[i] = 0
            k, hit2 = _march(vals, org, h, pts, cs, ce, cc, cr, icl, ic, ir, ss, se, sc, sr, isc,
                             role, finger, f, p2[:, j], p2_row, speed2, dq,
                             kmax, pose, tol, True, m, flags, counter, min_adv, last_d, last_j, hit_flags)
            jd[s, f] = j + k  # a distal or drive contact (or the curl limit) stops it; it stays encompassing
