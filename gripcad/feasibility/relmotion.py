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
