"""numba kernel of the interference sweep's per-pair relative motion: the same quantities as
``interference.relative_poses`` + ``interference.relative_step`` (same formulas, IEEE arithmetic, no fast-math),
computed in one pass over (pair, pose) without the (P, m, 3, 3) temporaries and the gathered pose copies.

Imported lazily (numba) by ``InterferenceEngine.sweep``.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

_SIGNS = np.array([[1.0, 1.0, 1.0], [1.0, 1.0, -1.0], [1.0, -1.0, 1.0], [1.0, -1.0, -1.0]])


@nb.njit(cache=True)
def _kernel(poses, ia, ib, ctr_b, half_b, signs, rel_R, rel_t, step):  # pragma: no cover - compiled
    n, m = ia.size, poses.shape[1]
    c = np.empty((m, 3))
    q = np.empty((3, 3))
    for p in range(n):
        a, b = ia[p], ib[p]
        for k in range(m):
            for r in range(3):
                for col in range(3):
                    rel_R[p, k, r, col] = (poses[a, k, 0, r] * poses[b, k, 0, col] + poses[a, k, 1, r]
                                           * poses[b, k, 1, col] + poses[a, k, 2, r] * poses[b, k, 2, col])
                d0 = poses[b, k, 0, 3] - poses[a, k, 0, 3]
                d1 = poses[b, k, 1, 3] - poses[a, k, 1, 3]
                d2 = poses[b, k, 2, 3] - poses[a, k, 2, 3]
                rel_t[p, k, r] = poses[a, k, 0, r] * d0 + poses[a, k, 1, r] * d1 + poses[a, k, 2, r] * d2
            for r in range(3):
                c[k, r] = (rel_R[p, k, r, 0] * ctr_b[p, 0] + rel_R[p, k, r, 1] * ctr_b[p, 1]
                           + rel_R[p, k, r, 2] * ctr_b[p, 2]) + rel_t[p, k, r]
        h2 = half_b[p, 0] ** 2 + half_b[p, 1] ** 2 + half_b[p, 2] ** 2
        for k in range(m - 1):
            e0, e1, e2 = c[k + 1, 0] - c[k, 0], c[k + 1, 1] - c[k, 1], c[k + 1, 2] - c[k, 2]
            dc = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
            # Q = R_k^T R_{k+1}: only its trace and skew part are needed
            for r in range(3):
                for col in range(3):
                    q[r, col] = (rel_R[p, k, 0, r] * rel_R[p, k + 1, 0, col] + rel_R[p, k, 1, r]
                                 * rel_R[p, k + 1, 1, col] + rel_R[p, k, 2, r] * rel_R[p, k + 1, 2, col])
            cs = ((q[0, 0] + q[1, 1] + q[2, 2]) - 1.0) * 0.5
            if cs < -1.0:
                cs = -1.0
            elif cs > 1.0:
                cs = 1.0
            w0, w1, w2 = q[2, 1] - q[1, 2], q[0, 2] - q[2, 0], q[1, 0] - q[0, 1]
            wn = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
            if wn < 1e-300:  # NaN stays NaN (as np.maximum)
                wn = 1e-300
            u0, u1, u2 = w0 / wn, w1 / wn, w2 / wn
            perp = -np.inf
            nan = False
            for s in range(4):
                al = (signs[s, 0] * half_b[p, 0]) * u0 + (signs[s, 1] * half_b[p, 1]) * u1 \
                    + (signs[s, 2] * half_b[p, 2]) * u2
                v = h2 - al * al
                if v < 0.0:  # NaN stays NaN (as np.maximum)
                    v = 0.0
                v = math.sqrt(v)
                if math.isnan(v):
                    nan = True
                elif v > perp:
                    perp = v
            if nan:  # as ndarray.max: NaN propagates
                perp = np.nan
            step[p, k] = dc + 2.0 * math.sin(0.5 * math.acos(cs)) * perp


def relative_motion(poses: np.ndarray, ia: np.ndarray, ib: np.ndarray, ctr_b: np.ndarray,
                    half_b: np.ndarray | None) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """b's pose in a's frame for pairs (ia, ib) at every pose, and (when ``half_b`` is given) the exact max
    relative displacement of b's box between consecutive poses.

    poses : (I, m, 4, 4); ia, ib : (P,) int instance rows; ctr_b, half_b : (P, 3) mm, b's local box centre and
    half extents. Returns rel_R (P, m, 3, 3), rel_t (P, m, 3) mm, step (P, m-1) mm (None without ``half_b``);
    NaN for unreachable (NaN) poses, as the numpy functions give.
    """
    poses = np.ascontiguousarray(poses, dtype=np.float64)
    ia = np.ascontiguousarray(ia, dtype=np.int64)
    ib = np.ascontiguousarray(ib, dtype=np.int64)
    n, m = ia.size, poses.shape[1]
    rel_R = np.empty((n, m, 3, 3))
    rel_t = np.empty((n, m, 3))
    step = np.empty((n, max(m - 1, 0)))
    hb = np.zeros((n, 3)) if half_b is None else np.ascontiguousarray(half_b, dtype=np.float64)
    _kernel(poses, ia, ib, np.ascontiguousarray(ctr_b, dtype=np.float64), hb, _SIGNS, rel_R, rel_t, step)
    return rel_R, rel_t, (None if half_b is None else step)


@nb.njit(cache=True)
def _box_kernel(lo, hi, corners, rel_R, rel_t, A, B, pi, ki, mg, ok, contain):  # pragma: no cover - compiled
    cb = np.empty((8, 3))
    for n in range(pi.size):
        p, k = pi[n], ki[n]
        a, b = A[p], B[p]
        good = True
        inside_any = False
        for side in range(2):
            u, v = (a, b) if side == 0 else (b, a)  # v's box corners placed in u's frame
            for c in range(8):
                for r in range(3):
                    if side == 0:  # corners_b @ R^T + t
                        cb[c, r] = (corners[v, c, 0] * rel_R[p, k, r, 0] + corners[v, c, 1] * rel_R[p, k, r, 1]
                                    + corners[v, c, 2] * rel_R[p, k, r, 2]) + rel_t[p, k, r]
                    else:  # corners_a @ R + (-(R^T t))
                        tt = -(rel_R[p, k, 0, r] * rel_t[p, k, 0] + rel_R[p, k, 1, r] * rel_t[p, k, 1]
                               + rel_R[p, k, 2, r] * rel_t[p, k, 2])
                        cb[c, r] = (corners[v, c, 0] * rel_R[p, k, 0, r] + corners[v, c, 1] * rel_R[p, k, 1, r]
                                    + corners[v, c, 2] * rel_R[p, k, 2, r]) + tt
            inside = True
            for r in range(3):
                lo_b, hi_b = cb[0, r], cb[0, r]
                for c in range(1, 8):
                    lo_b = min(lo_b, cb[c, r])
                    hi_b = max(hi_b, cb[c, r])
                gap = max(lo[u, r] - hi_b, lo_b - hi[u, r])
                if not gap <= mg[n]:
                    good = False
                if not (lo_b >= lo[u, r] and hi_b <= hi[u, r]):
                    inside = False
            inside_any = inside_any or inside
        ok[n] = good
        contain[n] = inside_any


def box_overlap(lo: np.ndarray, hi: np.ndarray, corners: np.ndarray, rel_R: np.ndarray, rel_t: np.ndarray,
                A: np.ndarray, B: np.ndarray, pi: np.ndarray, ki: np.ndarray,
                mg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The sweep's second broad phase at (pair pi, pose ki) entries: b's box in a's own frame against a's
    tight box and the other way round (``interference._box_gap`` twice). lo, hi : (I, 3) local boxes; corners :
    (I, 8, 3); rel_R, rel_t from :func:`relative_motion`; A, B : (P',) instance rows; mg : (N,) margins mm.
    Returns ok (N,) (no axis gap > margin either way) and contain (N,) (one box inside the other)."""
    n = np.asarray(pi).size
    ok = np.empty(n, dtype=np.bool_)
    contain = np.empty(n, dtype=np.bool_)
    _box_kernel(np.ascontiguousarray(lo, dtype=np.float64), np.ascontiguousarray(hi, dtype=np.float64),
                np.ascontiguousarray(corners, dtype=np.float64), rel_R, rel_t,
                np.ascontiguousarray(A, dtype=np.int64), np.ascontiguousarray(B, dtype=np.int64),
                np.ascontiguousarray(pi, dtype=np.int64), np.ascontiguousarray(ki, dtype=np.int64),
                np.ascontiguousarray(mg, dtype=np.float64), ok, contain)
    return ok, contain
